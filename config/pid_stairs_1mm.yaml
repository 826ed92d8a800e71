# PID stair-step experiment on the simulated rig (chapter section 2.4.4): the chapter's
# initial gains (Kp 1000, Ki 500, Kd 0), the 60 s stair step with a 1 mm target.
#   ros2_ws/rig.sh config/pid_stairs_1mm.yaml out/pid_stairs_1mm
rig:
  ros__parameters:
    base_files: [simulated_rig.yaml]
run_experiment:
  ros__parameters:
    reference: {kind: stairs, amplitude_m: 1.0e-3, hold_s: 15.0}
    duration_s: 60.0
    sample_rate_hz: 10.0
    mode: pid
    kp: 1000.0                   # V/m
    ki: 500.0                    # V/(m s)
    kd: 0.0                      # V s/m
    label: pid_stairs_1mm
