# A set point on the rotary joint (chapter section 2.4.1): the loop on the joint's angle
# (controller measured_signal: joint_angle), holding 0.02 rad for 30 s with the gains IFT
# found on this joint in-process (ipmc_control/test/test_joint_loop.py: three iterations
# from Kp 30, Ki 10, Kd 0 at 0.02 rad; J 1.80e-4 -> 8.7e-5 rad^2). Gains are per radian.
# The joint is docs/devices-note.md's; the strip, its driver and noise the simulated rig's.
#   ros2_ws/rig.sh config/rotary_joint_hold_0p02rad.yaml out/rotary_joint_hold
rig:
  ros__parameters:
    base_files: [simulated_rig.yaml]
plant_sim:
  ros__parameters:
    device: rotary_joint
controller:
  ros__parameters:
    measured_signal: joint_angle
    derivative_filter_s: 0.0     # s: as the gains were tuned (the base file filters 0.3 s)
run_experiment:
  ros__parameters:
    reference: {kind: step, amplitude_m: 0.02}   # rad (the field keeps its name)
    duration_s: 30.0
    sample_rate_hz: 10.0
    mode: pid
    kp: 76.5                     # V/rad
    ki: 9.26                     # V/(rad s)
    kd: 13.0                     # V s/rad
    label: rotary_joint_hold_0p02rad
