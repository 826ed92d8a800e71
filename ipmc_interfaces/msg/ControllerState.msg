# What the controller did at one sample; published every sample it answers.

std_msgs/Header header

# Sequence number of the actuator state this sample answers.
uint64 sequence

# Sample index within the running experiment (0 at its first sample).
uint64 experiment_sample

# Reference [m]: a displacement, or with the controller's measured_signal joint_angle a
# joint angle [rad] (as measurement and error).
float64 reference

# Measured signal [m]: the laser's displacement, or the joint's angle [rad].
float64 measurement

# Control error reference - measurement, e = r - y [m or rad]: what the PID acts on.
# Everywhere in this toolkit the error has this sign (eq. 2.15 squares it; IFT's y~ = y - r
# is -e).
float64 error

# Output voltage after saturation [V].
float64 output

# Gains in use: Kp [V/m], Ki [V/(m s)], Kd [V s/m].
float64 kp
float64 ki
float64 kd

# "pid" or "gain_scheduled"; "idle" when no experiment runs.
string mode

# True when the output was limited by the controller's own bounds at this sample.
bool saturated

# True when the actuator applied less than the previous sample's output (its own clamp or
# slew limit): that previous sample was saturated too, wherever the limit sits. A record of
# the experiment marks sample k saturated when `saturated` holds at k or `actuator_limited`
# at k + 1 (ipmc_control.loop_record.saturation).
bool actuator_limited
