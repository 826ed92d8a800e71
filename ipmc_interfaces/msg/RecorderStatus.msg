# What the recorder has written of the experiment it records (or has last closed).
# Published every status_period_s while recording and once when the bag closes.

std_msgs/Header header

# Directory of the bag being written ("" before the first recording).
string bag_path

# True once the bag is closed (complete, or forced); complete: every sample of the window
# is in it.
bool closed
bool complete

# Samples the window holds, and controller states / actuator states written so far.
uint64 samples
uint64 controller_states
uint64 actuator_states

# Over the controller states written so far: J of eq. 2.15 [m^2], the fraction of
# saturated samples, the latest control error r - y [m].
float64 cost_j
float64 saturated_fraction
float64 last_error_m

# Wall-clock time from the first to the last message written [s].
float64 wall_time_s
string message
