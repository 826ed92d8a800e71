# IFT auto-tuning on the simulated rig (chapter section 2.4.4): 5 iterations of a normal
# and a gradient experiment at 1.5 mm from Kp 1000, Ki 500, Kd 0.
#   ros2_ws/rig.sh config/ift_tune_1p5mm.yaml out/ift_1p5mm --job tune
rig:
  ros__parameters:
    base_files: [simulated_rig.yaml]
tune:
  ros__parameters:
    target_m: 1.5e-3             # m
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
    label: ift_1p5mm
