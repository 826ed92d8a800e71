# IFT sweep on the simulated rig (chapter sections 2.4.4-2.4.5): the tune: section of
# ift_tune_1p5mm.yaml run at every target of sweep: targets_m (the chapter's nine, 0.1-3 mm),
# our Table 2.3, and the schedule K = a ln(r) + b fitted to the targets at or above the
# cut-off.
#   ros2_ws/rig.sh config/ift_sweep.yaml out/ift_sweep --job sweep
rig:
  ros__parameters:
    base_files: [ift_tune_1p5mm.yaml]
tune:
  ros__parameters:
    label: sweep                 # each target's session: sweep_<target>um
sweep:
  ros__parameters:
    targets_m: [1.0e-4, 2.0e-4, 3.0e-4, 5.0e-4, 1.0e-3, 1.5e-3, 2.0e-3, 2.5e-3, 3.0e-3]
    schedule_cutoff_m: 3.0e-4    # m; targets below it do not enter the fit (chapter)
    schedule_fit: least_squares  # the chapter's; theil_sen when one target's gains are far off
