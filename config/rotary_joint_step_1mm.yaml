# The rotary joint of chapter section 2.4.1 on the simulated rig: the strip's tip in the slot
# of a 30.1 mm, 1.1 g linkage on a pivot (ipmc_sim/devices/rotary_joint.py), the chapter's
# initial PID on the strip's own laser reading (1 mm for 30 s) while it turns the joint.
# The bag's /actuator_state carries the joint's angle (joint_angle [rad]) and the tip's
# push on the slot (force [N]). What it shows: stick-slip. The strip pushes the slot wall
# until its force passes the joint's 0.084 gf friction (the reading stays near 0 while the
# integrator winds up to 3 V), then the joint breaks away and the reading jumps to 1.7 mm,
# where the stuck joint holds it until the voltage has run down past -2 V: a laser on the
# strip cannot steer a joint with friction, which is why the chapter controls the joint's
# angle (the loop on joint_angle is issue #31's next step).
#   ros2_ws/rig.sh config/rotary_joint_step_1mm.yaml out/rotary_joint_step_1mm
rig:
  ros__parameters:
    base_files: [simulated_rig.yaml]
plant_sim:
  ros__parameters:
    device: rotary_joint
    linkage_length_m: 0.0301      # m, pivot to slot (the chapter)
    linkage_mass_kg: 0.0011       # kg (the chapter)
    slot_clearance_m: 1.0e-4      # m each side (not in the chapter: a printed slot's play)
    joint_friction_n: 8.2376e-4   # N at the slot: the chapter's 0.084 gf blocking force
    joint_damping_n_m_s: 0.0      # N m s
    joint_limit_rad: 0.6981       # rad, the chapter's +-40 degree stops
run_experiment:
  ros__parameters:
    reference: {kind: step, amplitude_m: 1.0e-3}
    duration_s: 30.0
    sample_rate_hz: 10.0
    mode: pid
    kp: 1000.0                   # V/m
    ki: 500.0                    # V/(m s)
    kd: 0.0                      # V s/m
    label: rotary_joint_step_1mm
