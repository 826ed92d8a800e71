# The gain schedule over joint targets (chapter sections 2.4.1 and 2.4.5 together): IFT on
# the rotary joint's angle at micro (10, 20 mrad) to macro (50 mrad) targets, each from
# Kp 150 V/rad, Ki 150 V/(rad s), Kd 0, and K = a ln(r) + b fitted with r in radians. The
# controller's measured_signal makes every target, J and gain per radian (the keys keep
# their _m names). Measured (2026-12-25): Kp 600 / 298 / 219 V/rad, J down 64 / 9 / 14%.
# Outside the list: below 10 mrad the joint does not break away within a 15 s stair at
# these gains (R singular); at 100 mrad every Gauss-Newton step raised J (three halved
# retries, the initial gains kept: not a tuned point); above 0.2 rad the stair saturates
# the 3 V driver most of the time.
#   ros2_ws/rig.sh config/rotary_joint_sweep.yaml out/rotary_joint_sweep --job sweep
rig:
  ros__parameters:
    base_files: [simulated_rig.yaml]
plant_sim:
  ros__parameters:
    device: rotary_joint
controller:
  ros__parameters:
    measured_signal: joint_angle
    derivative_filter_s: 0.0     # s: the gains of ipmc_control/test/test_joint_loop.py's
tune:
  ros__parameters:
    iterations: 3
    kp: 150.0                    # initial gains: V/rad, V/(rad s), V s/rad
    ki: 150.0
    kd: 0.0
    duration_s: 60.0             # the stair step: +target, 0, -target, 0, 15 s each
    sample_rate_hz: 10.0
    label: joint_sweep           # each target's session: joint_sweep_<target>urad
sweep:
  ros__parameters:
    targets_m: [0.01, 0.02, 0.05]   # rad
    schedule_cutoff_m: 0.01      # rad; gains held below it
    schedule_fit: least_squares
