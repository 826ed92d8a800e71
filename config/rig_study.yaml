# Which features of the rig make IFT tune as on the chapter's rig (issue 4): the IFT sweep
# of config/ift_sweep.yaml run offline (in-process, same Tuner and SimulatedRig as the
# graph) on variants of the simulated rig; each variant lays its plant_sim settings over
# the plant_sim section of the base files.
#   ros2_ws/run.sh ipmc_control rig_study --config config/rig_study.yaml --out out/rig_study
rig:
  ros__parameters:
    base_files: [ift_sweep.yaml]       # the rig, the controller and the tune: section
tune:
  ros__parameters:
    effort_weight: 0.0                 # the chapter's J (eq. 2.15), as the study ran it
rig_study:
  ros__parameters:
    targets_m: [1.0e-4, 2.0e-4, 3.0e-4, 5.0e-4, 1.0e-3, 1.5e-3, 2.0e-3, 2.5e-3, 3.0e-3]
    variants: [quasi_static, noise_10um, mode_water, mode_water_delay, mode_water_filter,
               mode_water_delay_noise_10um, chapter_rig]
    # The first six are the chapter's model as scaled by its own laws (Table 2.2, C_EM as
    # fast as on the 0.7 mm sample) with a 2 um laser, as docs/ift-note.md section 5 ran them.
    quasi_static: {parameters_file: config/materials/nafion_pt_table_2_2.yaml,
                   laser_noise_m: 2.0e-6}
    noise_10um: {parameters_file: config/materials/nafion_pt_table_2_2.yaml,
                 laser_noise_m: 1.0e-5}
    # First bending mode in water, computed from the strip (30 mm free, 10 x 0.2 mm,
    # E = 175.7 MPa, 2000 kg/m^3) with the added mass of water (pi/4 rho_w w^2 per length):
    # 2.34 Hz (10.6 Hz in air), damping ratio 0.2 (medium: water).
    mode_water: {parameters_file: config/materials/nafion_pt_table_2_2.yaml,
                 laser_noise_m: 2.0e-6, beam_dynamics: first_mode}
    mode_water_delay: {parameters_file: config/materials/nafion_pt_table_2_2.yaml,
                       laser_noise_m: 2.0e-6, beam_dynamics: first_mode, sensor_delay_s: 0.1}
    mode_water_filter: {parameters_file: config/materials/nafion_pt_table_2_2.yaml,
                        laser_noise_m: 2.0e-6, beam_dynamics: first_mode,
                        sensor_filter_s: 0.1}
    mode_water_delay_noise_10um: {parameters_file: config/materials/nafion_pt_table_2_2.yaml,
                                  beam_dynamics: first_mode, sensor_delay_s: 0.1,
                                  laser_noise_m: 1.0e-5}
    # The default simulated rig (config/simulated_rig.yaml): the strip, its driver's dead
    # band and the noise floor the chapter's own J point to (docs/chapter-case.md).
    chapter_rig: {}
