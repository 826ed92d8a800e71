# Voltages a device of several strips should apply, one per strip in actuator order, held
# until the next command (zero-order hold). A command whose count differs from the
# device's strips is refused (0 V on every strip).

std_msgs/Header header

# Sequence number of the device state this command answers. In lockstep the plant advances
# from that sample only when the command carrying its sequence has arrived.
uint64 sequence

# The program's sample this command plays: 0, 1, ... one per state answered, so a state
# dropped in real time skips no sample of the program (the controller's experiment_sample).
uint64 experiment_sample

# Commanded voltage of each strip [V]. Non-finite values are refused (0 V on every strip).
float64[] voltages

# The run this command belongs to; as VoltageCommand's run_id.
string run_id
