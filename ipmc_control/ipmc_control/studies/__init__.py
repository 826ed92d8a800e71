"""The library parts of the control studies, free of ROS so that a notebook can import them:
`comparison` (GS against PID, section 2.4.6), `sweep` (our Table 2.3 and the schedule fit,
section 2.4.5), `rig_study` (which rig features reproduce the chapter's IFT trends). The
CLIs of the same names only add the ROS calls, the files and the printing."""
