# Gain schedule K = a ln(r) + b (r in m) fitted by IFT on the simulated rig:
#   ros2_ws/rig.sh config/ift_sweep.yaml out/ift_sweep --job sweep   (-> schedule.yaml)
# a in V/m, V/(m s), V s/m per ln(m); b in V/m, V/(m s), V s/m; cut-off in m.
controller:
  ros__parameters:
    schedule_cutoff_m: 0.0003
    schedule_kd_a: -22.187455663965327
    schedule_kd_b: 1523.8096267210606
    schedule_ki_a: -210.18074485733658
    schedule_ki_b: -244.46021078835224
    schedule_kp_a: -592.5804316219868
    schedule_kp_b: -1565.0412525427705
