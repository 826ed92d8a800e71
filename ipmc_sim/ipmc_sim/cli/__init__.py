"""Command-line tools of ipmc_sim (run with `ros2 run ipmc_sim <tool>`)."""
