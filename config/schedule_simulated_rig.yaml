# Gain schedule K = a ln(r) + b (r in m) fitted by IFT on the simulated rig (the chapter
# rig of issue 11: n 0.79, 58 um noise; derivative filter 0.3 s, effort weight 3e-8 m^2/V^2;
# R^2 0.31 / 0.72 / 0.69 for Kp / Ki / Kd):
#   ros2_ws/rig.sh config/ift_sweep.yaml out/ift_sweep --job sweep   (-> schedule.yaml)
# a in V/m, V/(m s), V s/m per ln(m); b in V/m, V/(m s), V s/m; cut-off in m.
controller:
  ros__parameters:
    schedule_cutoff_m: 0.0003
    schedule_kd_a: 256.297096207722
    schedule_kd_b: 1956.931090824723
    schedule_ki_a: 358.74632918824784
    schedule_ki_b: 3091.8696357519607
    schedule_kp_a: 505.984359412358
    schedule_kp_b: 6323.277628258572
