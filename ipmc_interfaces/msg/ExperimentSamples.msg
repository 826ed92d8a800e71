# The samples of one closed-loop experiment as the controller saw them, in the order of
# ControllerState.experiment_sample (the experiment's bag holds the same samples). It
# travels in action results so that a client needs no access to the recorder's disk.

# Time of each sample since the experiment's first one, from the actuator's stamps [s].
float64[] time_s

# Reference r [m], measured displacement y [m] (NaN: no reading), controller output after
# saturation [V], and whether the output was limited at that sample.
float64[] reference_m
float64[] measurement_m
float64[] output_v
bool[] saturated
