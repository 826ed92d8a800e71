# State of a device of several IPMC strips (the stepper motor) at one sample: every strip,
# in actuator order (entry j of each array is strip j), and the mechanism's angle. One
# message per sample whatever the number of strips, so a lockstep sample stays atomic
# (docs/devices-note.md). One-strip devices publish ActuatorState instead.

# Time of the sample (simulated time in lockstep, wall clock otherwise); frame_id names the
# device (e.g. "ipmc").
std_msgs/Header header

# Sample counter, +1 per sample since the publisher started; a gap means a lost sample.
uint64 sequence

# Per strip: voltage across its clamp electrodes [V], its current [A] (positive into the
# positive electrode), its laser displacement [m] (NaN: no valid reading), its tip angle
# relative to the undeformed strip [rad] (NaN: not measured) and the force its tip exerts
# on the mechanism [N] (NaN: not measured; negative: the mechanism pushes into it).
float64[] applied_voltage
float64[] current
float64[] displacement
float64[] tip_angle
float64[] force

# The mechanism's angle (the stepper's shaft, from its start) [rad]; NaN when not measured.
float64 angle
