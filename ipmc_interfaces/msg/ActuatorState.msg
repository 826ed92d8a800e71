# State of one cantilevered IPMC actuator at one sample, from the plant simulator or the
# hardware driver (the two publish the same message, so consumers cannot tell them apart).

# Time of the sample (simulated time in lockstep, wall clock otherwise); frame_id names the
# actuator (e.g. "ipmc").
std_msgs/Header header

# Sample counter, +1 per sample since the publisher started; a gap means a lost sample.
uint64 sequence

# Voltage across the clamp electrodes at this sample [V].
float64 applied_voltage

# Total current drawn by the IPMC [A]; positive into the positive electrode.
float64 current

# Displacement seen by the displacement (laser) sensor, perpendicular to the undeformed beam,
# positive toward the positive electrode [m]. NaN when the sensor has no valid reading.
float64 displacement

# Tip angle relative to the undeformed beam [rad]. NaN when not measured (e.g. real hardware).
float64 tip_angle

# Force the tip exerts on an obstacle, perpendicular to the undeformed beam [N].
# NaN when not measured.
float64 force

# Angle of the joint a strip drives (rotary joint, stepper), from its own encoder [rad].
# NaN when there is none.
float64 joint_angle
