"""Lifecycle driver node for a real IPMC rig (voltage driver and laser sensor).

No nodes yet: they arrive with the node-graph issue (#3).
"""
