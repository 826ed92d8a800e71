"""PID and gain-scheduled control of IPMC actuators, experiments and their bags.

Pure modules (no rclpy, no clock): pid, schedule, reference, cost, bags.
Nodes: controller_node, experiment_runner_node, recorder_node.
"""
