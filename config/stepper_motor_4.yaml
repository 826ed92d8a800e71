# The chapter's four-strip stepper motor (section 2.3.4, Fig. 2.18): two pairs 135 degrees
# apart round the shaft, turning without pause; the strips, the layout and the shaft as
# config/stepper_motor_2.yaml's (the defaults of ipmc_sim/devices/stepper_motor.py).
plant_sim:
  ros__parameters:
    device: stepper_motor
    time_mode: lockstep
    actuator_count: 4
    pair_angle_rad: 2.356194490192345    # 135 degrees
    parameters_file: config/materials/nafion_pt_chapter_rig.yaml
    length_total_m: 0.035
    length_clamped_m: 0.005
    width_m: 0.010
    thickness_m: 0.0002
    laser_position_m: 0.020
    sample_rate_hz: 10.0
driver:                              # rig.sh --hardware: the board of the 4 strips
  ros__parameters:
    channels: 4
stepper_sequencer:
  ros__parameters:
    actuator_count: 4
    pair_angle_rad: 2.356194490192345
    voltage_v: 3.0
    step_time_s: 8.0
    pause_s: 0.0                         # one pair steps while the other returns
    steps: 8                             # one turn
