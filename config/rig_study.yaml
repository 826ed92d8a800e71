# Which features of the rig make IFT tune as on the chapter's rig (issue 4): the IFT sweep
# of config/ift_sweep.yaml run offline (in-process, same Tuner and SimulatedRig as the
# graph) on variants of the simulated rig; each variant lays its plant_sim settings over
# the plant_sim section below.
#   ros2_ws/run.sh ipmc_control rig_study --config config/rig_study.yaml --out out/rig_study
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
ift_supervisor:
  ros__parameters:
    experiment_timeout_s: 600.0
tune:
  ros__parameters:
    target_m: 1.5e-3             # m (each sweep target replaces it)
    iterations: 5
    kp: 1000.0                   # initial gains: V/m, V/(m s), V s/m (chapter)
    ki: 500.0
    kd: 0.0
    step_size_kp: 1.0            # gamma of eq. 2.17 (chapter)
    step_size_ki: 1.0
    step_size_kd: 0.5
    max_change: 1.0              # the 100% rule
    duration_s: 60.0             # the stair step: +target, 0, -target, 0, 15 s each
    sample_rate_hz: 10.0
    label: sweep
rig_study:
  ros__parameters:
    targets_m: [1.0e-4, 2.0e-4, 3.0e-4, 5.0e-4, 1.0e-3, 1.5e-3, 2.0e-3, 2.5e-3, 3.0e-3]
    variants: [quasi_static, noise_10um, mode_water, mode_water_delay, mode_water_filter,
               mode_water_delay_noise_10um]
    quasi_static: {}             # the chapter's model as it is (laser noise 2 um)
    noise_10um: {laser_noise_m: 1.0e-5}
    # First bending mode in water, computed from the strip (30 mm free, 10 x 0.2 mm,
    # E = 175.7 MPa, 2000 kg/m^3) with the added mass of water (pi/4 rho_w w^2 per length):
    # 2.34 Hz (10.6 Hz in air), damping ratio 0.2 (medium: water).
    mode_water: {beam_dynamics: first_mode}
    mode_water_delay: {beam_dynamics: first_mode, sensor_delay_s: 0.1}
    mode_water_filter: {beam_dynamics: first_mode, sensor_filter_s: 0.1}
    mode_water_delay_noise_10um: {beam_dynamics: first_mode, sensor_delay_s: 0.1,
                                  laser_noise_m: 1.0e-5}
