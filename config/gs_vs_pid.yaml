# GS against PID on the simulated rig (chapter section 2.4.6): a random stair step over
# micro and macro targets and the chapter's four sinusoids, each with the PID tuned at
# 1.5 mm and with the gain schedule at the 300 um and 500 um cut-offs.
#   ros2_ws/rig.sh config/gs_vs_pid.yaml out/gs_vs_pid --job compare [-- --pid-from F]
rig:
  ros__parameters:
    base_files: [simulated_rig.yaml]
compare:
  ros__parameters:
    # PID gains (V/m, V/(m s), V s/m): IFT at 1.5 mm on this rig (rig.sh
    # config/ift_tune_1p5mm.yaml --job tune); --pid-from a tuning.json replaces them.
    kp: 3088.45
    ki: 555.41
    kd: 89.64
    schedule_file: config/schedule_simulated_rig.yaml   # from rig.sh config/ift_sweep.yaml --job sweep
    cutoffs_m: [3.0e-4, 5.0e-4]  # m
    sample_rate_hz: 10.0
    # Run in this order; each name has its own mapping below (rcl parameter files allow
    # no list of mappings).
    references: [random_stair_step, sine_0p033Hz_500um, sine_0p033Hz_3mm, sine_0p1Hz_500um,
                 sine_0p1Hz_3mm]
    random_stair_step:           # micro targets at 30 s and 90 s, as in Fig. 2.24
      duration_s: 120.0
      reference: {kind: levels, hold_s: 15.0,
                  levels_m: [1.5e-3, 2.5e-3, 3.0e-4, -1.0e-3, 3.0e-3, 1.0e-3, 2.0e-4, 2.0e-3]}
    sine_0p033Hz_500um:
      duration_s: 60.0
      reference: {kind: sine, amplitude_m: 5.0e-4, frequency_hz: 0.033}
    sine_0p033Hz_3mm:
      duration_s: 60.0
      reference: {kind: sine, amplitude_m: 3.0e-3, frequency_hz: 0.033}
    sine_0p1Hz_500um:
      duration_s: 60.0
      reference: {kind: sine, amplitude_m: 5.0e-4, frequency_hz: 0.1}
    sine_0p1Hz_3mm:
      duration_s: 60.0
      reference: {kind: sine, amplitude_m: 3.0e-3, frequency_hz: 0.1}
