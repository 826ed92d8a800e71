# GS against PID on the simulated rig (chapter section 2.4.6): a random stair step over
# micro and macro targets and the chapter's four sinusoids, each with the PID tuned at
# 1.5 mm and with the gain schedule at the 300 um and 500 um cut-offs.
#   ros2_ws/rig.sh config/gs_vs_pid.yaml out/gs_vs_pid --job compare [-- --pid-from F]
plant_sim:
  ros__parameters:
    parameters_file: config/materials/nafion_pt_table_2_2.yaml
    length_total_m: 0.035
    length_clamped_m: 0.005
    width_m: 0.010
    thickness_m: 0.0002
    laser_position_m: 0.028      # m from the clamp edge
    laser_resolution_m: 3.0e-6   # Banner LG10A65PU
    laser_noise_m: 2.0e-6        # standard deviation
    seed: 1
    medium: water
    driver_limit_v: 3.0
    sample_rate_hz: 10.0
    time_mode: lockstep
driver:                          # used instead of plant_sim with rig.sh --hardware/--emulate
  ros__parameters:
    port: /dev/ttyUSB0           # the rig board (rig.sh --emulate points it at the emulator)
    rate_hz: 10.0
    hard_limit_v: 3.0
    clamp_v: 3.0
    slew_rate_v_per_s: 100.0
    watchdog_periods: 3
controller:
  ros__parameters:
    rate_hz: 10.0
    kp: 1000.0                   # V/m
    ki: 500.0                    # V/(m s)
    kd: 0.0                      # V s/m
    output_min_v: -3.0
    output_max_v: 3.0
    anti_windup: clamping
    derivative_on: error         # the 1-DOF PID of Fig. 2.20 that IFT (eq. 2.20) tunes
    derivative_filter_s: 0.1     # s; tames the derivative kick of a set-point step
recorder:
  ros__parameters:
    flush_period_s: 1.0
experiment_runner:
  ros__parameters:
    bag_root: bags
    plant_reset_service: plant_sim/reset
compare:
  ros__parameters:
    # PID gains (V/m, V/(m s), V s/m): IFT at 1.5 mm on this rig (rig.sh
    # config/ift_tune_1p5mm.yaml --job tune); --pid-from a tuning.json replaces them.
    kp: 2009.98
    ki: 1027.91
    kd: 1250.66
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
