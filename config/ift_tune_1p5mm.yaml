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
    # Not the chapter's eq. 2.15 (effort_weight 0): J + lambda/(2N) sum u^2 [m^2/V^2]. On
    # the rig's white 58 um floor (before its dead band) eq. 2.15 cannot see a chattering
    # voltage (the strip filters it out of y), so IFT drives Kp and Kd up until the voltage jumps by more than
    # 1 V on 15-22% of the samples (the schedule it gives, random stair step); with 3e-8 the
    # sweep's gains stay at 1000-4100 V/m (the chapter's 980-3093) and the jumps at 1-3%, for
    # 1-3% more J (docs/chapter-case.md section 5).
    effort_weight: 3.0e-8
    sample_rate_hz: 10.0
    label: ift_1p5mm
