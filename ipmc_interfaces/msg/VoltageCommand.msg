# Voltage the actuator should apply, held until the next command (zero-order hold).

std_msgs/Header header

# Sequence number of the actuator state this command answers. In lockstep the plant advances
# from that sample only when the command carrying its sequence has arrived.
uint64 sequence

# Commanded voltage across the clamp electrodes [V]. Non-finite values are refused (0 V).
float64 voltage

# The run this command belongs to (rig.sh gives the controller and the actuator the same
# identifier). An actuator with a run_id of its own ignores commands of any other run, so
# a second graph on the same ROS domain cannot drive it. "" on both sides: no check.
string run_id
