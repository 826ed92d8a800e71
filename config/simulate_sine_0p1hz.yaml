# A +/-3 V, 0.1 Hz sinusoid on the identification sample, 60 s at 1 kHz (Fig. 2.10).
simulate:
  ros__parameters:
    parameters_file: materials/nafion_pt_table_2_2.yaml
    geometry:
      length_total_m: 0.024
      length_clamped_m: 0.005
      width_m: 0.010
      thickness_m: 0.0007
    duration_s: 60.0
    output_rate_hz: 1000.0
    input:
      kind: sine
      amplitude_v: 3.0            # [V]
      frequency_hz: 0.1           # [Hz]
    blocked_force: false
