# Gain schedule K = a ln(r) + b (r in m) fitted by IFT on the simulated rig (the chapter
# rig of issue 11: n 0.79, 58 um noise; R^2 0.09 / 0.45 / 0.69 for Kp / Ki / Kd):
#   ros2_ws/rig.sh config/ift_sweep.yaml out/ift_sweep --job sweep   (-> schedule.yaml)
# a in V/m, V/(m s), V s/m per ln(m); b in V/m, V/(m s), V s/m; cut-off in m.
controller:
  ros__parameters:
    schedule_cutoff_m: 0.0003
    schedule_kd_a: 211.48352185720987
    schedule_kd_b: 1602.2718968182571
    schedule_ki_a: 440.4654992714465
    schedule_ki_b: 3872.6782021944105
    schedule_kp_a: 1228.489128535816
    schedule_kp_b: 13238.048081698871
