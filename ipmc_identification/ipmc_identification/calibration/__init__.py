"""Calibration of the material parameters (Table 2.2) from recordings (pure): how the
parameters are laid out for a fit (parametrization), what the model says a recording should
have shown (predictions), the staged least-squares fit with its statistics (fit), and the
files it leaves (report)."""
