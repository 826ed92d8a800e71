# PID stair-step experiment on the simulated rig (chapter section 2.4.4): the IFT sample
# (35 x 10 x 0.2 mm, 5 mm clamped) in water, laser as on the rig, control at 10 Hz, lockstep.
# One file for the whole graph: each node reads its own section.
#   ros2_ws/rig.sh config/pid_stairs_1mm.yaml out/pid_stairs_1mm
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
recorder:
  ros__parameters:
    flush_period_s: 1.0
experiment_runner:
  ros__parameters:
    bag_root: bags
    plant_reset_service: plant_sim/reset
run_experiment:
  ros__parameters:
    reference: {kind: stairs, amplitude_m: 1.0e-3, hold_s: 15.0}
    duration_s: 60.0
    sample_rate_hz: 10.0
    mode: pid
    kp: 1000.0
    ki: 500.0
    kd: 0.0
    label: pid_stairs_1mm
