# The chapter's two-strip stepper motor (section 2.3, Fig. 2.14): 35 x 10 x 0.2 mm strips,
# 5 mm clamped, on the chapter rig's material file; 8 s pulses at +-3 V with a pause as
# long as a step. The motor's layout and shaft (pin circle, friction, inertia) are the
# defaults of ipmc_sim/devices/stepper_motor.py, written out here with their reasons.
plant_sim:
  ros__parameters:
    device: stepper_motor
    time_mode: lockstep
    actuator_count: 2
    parameters_file: config/materials/nafion_pt_chapter_rig.yaml
    length_total_m: 0.035
    length_clamped_m: 0.005
    width_m: 0.010
    thickness_m: 0.0002
    laser_position_m: 0.020          # the strip's laser, 20 mm from the clamp
    pin_radius_m: 0.005              # the pins stand on a 5 mm circle
    tip_path_radius_m: 0.0045        # a tip's path cuts it over 51.7 deg
    rest_clearance_m: 0.0003         # a resting tip 0.3 mm behind the circle
    friction_radius_m: 0.001         # the chapter's 0.27 / 0.21 gf act on a 2 mm axle
    sample_rate_hz: 10.0
driver:                              # rig.sh --hardware: the board of the 2 strips
  ros__parameters:
    channels: 2
stepper_sequencer:
  ros__parameters:
    actuator_count: 2
    voltage_v: 3.0
    step_time_s: 8.0
    pause_s: 8.0                     # the two-strip motor pauses for the returning strip
    steps: 8                         # one turn
