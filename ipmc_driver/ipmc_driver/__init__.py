"""Hardware driver for an IPMC rig: voltage driver + laser sensor behind one safety layer.

Pure modules: safety, protocol. Transports: transport (interface, serial). Node: driver_node.
Tools: device_emulator (the plant model on a pseudo-terminal), driver_lifecycle.
"""
