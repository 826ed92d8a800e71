# A reference displacement trajectory, sampled by the controller at its own rate.

# "stairs": the chapter's stair step: +amplitude, 0, -amplitude, 0, each for hold_s.
# "levels": levels_m in turn, each for hold_s (e.g. a random stair-step sequence).
# "step": amplitude from t = 0. "sine": amplitude sin(2 pi frequency_hz t).
string kind

# Target displacement or amplitude [m].
float64 amplitude_m

# Time each level is held [s] ("stairs", "levels").
float64 hold_s

# Frequency [Hz] ("sine").
float64 frequency_hz

# Levels [m] ("levels").
float64[] levels_m
