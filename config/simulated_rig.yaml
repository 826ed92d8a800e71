# The simulated rig: the base file that every experiment file of this folder is laid over
# (`rig: base_files: [simulated_rig.yaml]`). The chapter's IFT sample (35 x 10 x 0.2 mm,
# 5 mm clamped) in water, the laser as on the rig, the 1-DOF PID of Fig. 2.20 at 10 Hz,
# lockstep. An experiment file sets only what differs, and its job's section.
# The strip, its driver and the noise are those the chapter's own closed-loop J point to
# (issue 11, docs/chapter-case.md): Table 2.2 with C_EM 3.1 times faster on this 0.2 mm
# strip and a 0.27 V dead band between driver and strip (both in the model file), and the
# 48 um noise floor of its sensor and electronics. The chapter's model as scaled by its own
# laws, with a 2 um laser: parameters_file nafion_pt_table_2_2.yaml, laser_noise_m 2.0e-6.
plant_sim:
  ros__parameters:
    parameters_file: config/materials/nafion_pt_chapter_rig.yaml
    length_total_m: 0.035
    length_clamped_m: 0.005
    width_m: 0.010
    thickness_m: 0.0002
    laser_position_m: 0.028      # m from the clamp edge
    laser_resolution_m: 3.0e-6   # Banner LG10A65PU
    laser_noise_m: 4.8e-5        # m, standard deviation (fitted to the chapter's J)
    current_noise_a: 2.0e-4      # A, standard deviation (a current sense of 0.2 mA rms)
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
# The controller's derivative is filtered, Kd s / (1 + T_f s) with T_f 0.3 s: on a white
# 58 um reading (the rig before its dead band) an unfiltered derivative makes the voltage
# jump by more than 1 V on most samples (the chapter's own schedule: 61% of the random stair step), which the chapter's
# smooth tracking rules out; at 0.3 s the same schedule jumps on 1% at the same J
# (bench/derivative_filter_chatter.py, docs/chapter-case.md section 5).
controller:
  ros__parameters:
    rate_hz: 10.0
    kp: 1000.0                   # V/m (the chapter's initial gains)
    ki: 500.0                    # V/(m s)
    kd: 0.0                      # V s/m
    output_min_v: -3.0
    output_max_v: 3.0
    anti_windup: clamping
    derivative_on: error         # the 1-DOF PID of Fig. 2.20 that IFT (eq. 2.20) tunes
    derivative_filter_s: 0.3     # s, T_f of the derivative filter
recorder:
  ros__parameters:
    flush_period_s: 1.0
experiment_runner:
  ros__parameters:
    bag_root: bags
    plant_reset_service: plant_sim/reset
    # A real rig (rig.sh --hardware, --emulate) is not reset but waited on until still: with
    # the 48 um noise the means of two 2.5 s halves differ by 14 um rms, so 50 um (3.7 sigma).
    rest_tolerance_m: 5.0e-5
ift_supervisor:
  ros__parameters:
    experiment_timeout_s: 600.0
