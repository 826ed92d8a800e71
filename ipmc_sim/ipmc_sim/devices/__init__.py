"""The simulated devices (pure, no ROS): every one a `device.Device`, picked by name.

- cantilever: one IPMC strip and a laser, ipmc_sim/rig.py's SimulatedRig (the default);
- first_order_delay: the chapter case's yardstick, a first-order-plus-delay strip
  (first_order.py), not an IPMC model;
- rotary_joint: the strip's tip in the slot of a linkage on a pivot (rotary_joint.py).
The plant node takes `device` and then that device's own settings table (registry.py).
"""
