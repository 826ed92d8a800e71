# Gain schedule K = a ln(r) + b (r in m) fitted by IFT on the simulated rig:
#   ros2_ws/rig.sh config/ift_sweep.yaml out/ift_sweep --job sweep   (-> schedule.yaml)
# a in V/m, V/(m s), V s/m per ln(m); b in V/m, V/(m s), V s/m; cut-off in m.
controller:
  ros__parameters:
    schedule_cutoff_m: 0.0003
    schedule_kd_a: -530.608255089844
    schedule_kd_b: -2370.127793440352
    schedule_ki_a: -379.4273473888976
    schedule_ki_b: -1494.4038553211083
    schedule_kp_a: -1051.3701449354523
    schedule_kp_b: -4742.482968632586
