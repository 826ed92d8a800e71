"""Hardware driver for an IPMC rig: voltage driver + laser sensor behind one safety layer.

Pure modules: safety, protocol (the line protocol a board speaks). Transport: transport
(serial). Node: driver_node. Tool: driver_lifecycle. The board's emulator, which runs the
plant model behind this protocol, is ipmc_sim's device_emulator.
"""
