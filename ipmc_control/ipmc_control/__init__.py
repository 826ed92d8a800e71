"""PID, gain-scheduled control and Iterative Feedback Tuning for IPMC actuators.

No nodes yet: they arrive with the node-graph issue (#3).
"""
