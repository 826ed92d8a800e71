# A 3 V step on the chapter's identification sample (24 x 10 x 0.7 mm, 5 mm clamped), 60 s
# at 1 kHz, as in Figs. 2.8 and 2.9. Run: ros2_ws/run.sh ipmc_sim simulate --config THIS --out DIR
simulate:
  ros__parameters:
    parameters_file: materials/nafion_pt_table_2_2.yaml   # relative to this file
    geometry:
      length_total_m: 0.024
      length_clamped_m: 0.005
      width_m: 0.010
      thickness_m: 0.0007
    segment_length_m: 0.001       # beam segment length [m], (0, L_B]
    duration_s: 60.0              # [s]
    output_rate_hz: 1000.0        # [Hz]
    input:
      kind: step                  # step | sine | pulse_train | stairs | recorded
      amplitude_v: 3.0            # [V]
      start_s: 0.0                # [s]
    laser:
      position_m: 0.015           # laser spot from the clamp edge [m], (0, L_B]
      resolution_m: 3.0e-6        # Banner LG10A65PU [m]
      noise_std_m: 0.0            # [m]
      seed: 0
    driver_limit_v: 10.0          # driver output limit [V], (0, 10]
    blocked_force: true           # also compute the force on a stop holding the tip at 0
    allow_extrapolation: false    # refuse |V| beyond Table 2.2's 3 V
