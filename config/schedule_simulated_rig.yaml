# Gain schedule K = a ln(r) + b (r in m) fitted by IFT on the simulated rig (the chapter
# rig of issue 11: n 0.90, 0.27 V dead band, 48 um noise; derivative filter 0.3 s, effort
# weight 3e-8 m^2/V^2; R^2 0.70 / 0.00 / 0.76 for Kp / Ki / Kd):
#   ros2_ws/rig.sh config/ift_sweep.yaml out/ift_sweep --job sweep   (-> schedule.yaml)
# a in V/m, V/(m s), V s/m per ln(m); b in V/m, V/(m s), V s/m; cut-off in m.
controller:
  ros__parameters:
    schedule_cutoff_m: 0.0003
    schedule_kd_a: 296.97430003680427
    schedule_kd_b: 2270.4634972404183
    schedule_ki_a: -5.590445306883754
    schedule_ki_b: 933.6247468657684
    schedule_kp_a: -826.4237575394529
    schedule_kp_b: -2199.1140853538272
