"""The chapter's control results (Table 2.3 and section 2.4.6), for reports beside ours.

Transcribed from ../shared/reference/chapter-numbers.yaml (checked against it by
test_schedule_reference.py). J in m^2.
"""
# target [m]: (Kp [V/m], Ki [V/(m s)], Kd [V s/m], J initial, J final, improvement [%])
TABLE_2_3 = {
    0.3e-3: (3092.56, 2813.93, 273.26, 3.2411e-9, 1.9618e-9, 39.47),
    0.5e-3: (2636.35, 2791.43, 483.04, 11.383e-9, 3.9523e-9, 65.28),
    1.0e-3: (2019.93, 1904.23, 436.34, 29.289e-9, 12.650e-9, 56.80),
    1.5e-3: (1480.53, 1903.93, 476.95, 58.403e-9, 26.322e-9, 54.93),
    2.0e-3: (1488.18, 1585.71, 539.94, 91.605e-9, 52.129e-9, 43.09),
    2.5e-3: (1577.95, 1128.05, 708.01, 296.87e-9, 113.38e-9, 61.81),
    3.0e-3: (980.449, 1040.13, 354.75, 288.56e-9, 127.93e-9, 55.66),
}

# Section 2.4.6: J of the PID tuned at 1.5 mm and of the gain-scheduled controller.
GS_VS_PID = {
    'random_stair_step': {'pid': 1.19e-7, 'gs': 1.02e-7},
    'sine_0p033Hz_500um': {'pid': 1.32e-9, 'gs': 1.15e-9},
    'sine_0p033Hz_3mm': {'pid': 6.55e-9, 'gs': 5.35e-9},
    'sine_0p1Hz_500um': {'pid': 16.3e-9, 'gs': 2.35e-9},
    'sine_0p1Hz_3mm': {'pid': 13.6e-8, 'gs': 6.96e-8},
}

# Section 2.3: the stepper motor the chapter built, and what drives it.
STEPPER_MOTOR = {
    'length_total_m': 0.035, 'length_clamped_m': 0.005, 'width_m': 0.010,   # its strip
    'pulse_voltage_v': 3.0, 'step_angle_deg': 45.0, 'four_ipmc_pair_phase_deg': 135.0,
    'friction_static_gf': 0.27, 'friction_dynamic_gf': 0.21,
}
