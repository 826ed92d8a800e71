# IFT's trends across noise seeds on the default rig, on the compliant-strip, loop-delay
# candidate (issue 11, docs/chapter-case.md section 2b) and on the small-capacitance,
# loop-delay one, and on the first-order-plus-delay yardstick fitted on all 24 J (section
# 2c): the sweep of config/ift_sweep.yaml
# in-process, each target on a fresh rig, with the default tune (effort weight 3e-8
# m^2/V^2, derivative filter 0.3 s). The laser noise seeds the gains depend on.
#   ros2_ws/run.sh ipmc_control rig_study --config config/rig_study_seeds.yaml --out DIR
rig:
  ros__parameters:
    base_files: [ift_sweep.yaml]
rig_study:
  ros__parameters:
    targets_m: [1.0e-4, 2.0e-4, 3.0e-4, 5.0e-4, 1.0e-3, 1.5e-3, 2.0e-3, 2.5e-3, 3.0e-3]
    variants: [default_seed_1, default_seed_2, default_seed_3, default_seed_4,
               candidate_seed_1, candidate_seed_2, candidate_seed_3, candidate_seed_4,
               small_capacitance_seed_1, small_capacitance_seed_2, small_capacitance_seed_3,
               small_capacitance_seed_4, yardstick_seed_1, yardstick_seed_2,
               yardstick_seed_3, yardstick_seed_4]
    default_seed_1: {seed: 1}
    default_seed_2: {seed: 2}
    default_seed_3: {seed: 3}
    default_seed_4: {seed: 4}
    candidate_seed_1: {parameters_file: config/materials/nafion_pt_compliant_delay_candidate.yaml,
                       laser_noise_m: 3.0e-5, seed: 1}
    candidate_seed_2: {parameters_file: config/materials/nafion_pt_compliant_delay_candidate.yaml,
                       laser_noise_m: 3.0e-5, seed: 2}
    candidate_seed_3: {parameters_file: config/materials/nafion_pt_compliant_delay_candidate.yaml,
                       laser_noise_m: 3.0e-5, seed: 3}
    candidate_seed_4: {parameters_file: config/materials/nafion_pt_compliant_delay_candidate.yaml,
                       laser_noise_m: 3.0e-5, seed: 4}
    small_capacitance_seed_1: {parameters_file: config/materials/nafion_pt_small_capacitance_candidate.yaml,
                               laser_noise_m: 3.0e-5, seed: 1}
    small_capacitance_seed_2: {parameters_file: config/materials/nafion_pt_small_capacitance_candidate.yaml,
                               laser_noise_m: 3.0e-5, seed: 2}
    small_capacitance_seed_3: {parameters_file: config/materials/nafion_pt_small_capacitance_candidate.yaml,
                               laser_noise_m: 3.0e-5, seed: 3}
    small_capacitance_seed_4: {parameters_file: config/materials/nafion_pt_small_capacitance_candidate.yaml,
                               laser_noise_m: 3.0e-5, seed: 4}
    # The yardstick of chapter_case's first_order_delay_all, rounded: 2.46 mm/V, 1.38 s,
    # 0.22 s delay, 0.27 V band, 13 um.
    yardstick_seed_1: {plant_model: first_order_delay, gain_m_per_v: 2.46e-3,
                         time_constant_s: 1.38, sensor_delay_s: 0.22, dead_band_v: 0.27,
                         laser_noise_m: 1.3e-5, seed: 1}
    yardstick_seed_2: {plant_model: first_order_delay, gain_m_per_v: 2.46e-3,
                         time_constant_s: 1.38, sensor_delay_s: 0.22, dead_band_v: 0.27,
                         laser_noise_m: 1.3e-5, seed: 2}
    yardstick_seed_3: {plant_model: first_order_delay, gain_m_per_v: 2.46e-3,
                         time_constant_s: 1.38, sensor_delay_s: 0.22, dead_band_v: 0.27,
                         laser_noise_m: 1.3e-5, seed: 3}
    yardstick_seed_4: {plant_model: first_order_delay, gain_m_per_v: 2.46e-3,
                         time_constant_s: 1.38, sensor_delay_s: 0.22, dead_band_v: 0.27,
                         laser_noise_m: 1.3e-5, seed: 4}
