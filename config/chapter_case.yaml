# The chapter's rig as the measured data (issue 11): the 24 J the chapter reports (Table 2.3:
# IFT stair step at 0.3-3 mm, initial and tuned gains; section 2.4.6: PID and GS on a random
# stair step and four sines) replayed on variants of the simulated rig. A value [low, high]
# is fitted to Table 2.3's 14 J; section 2.4.6's 10 are held out.
#   ros2_ws/run.sh ipmc_control chapter_case --config config/chapter_case.yaml --out out/chapter_case
rig:
  ros__parameters:
    base_files: [simulated_rig.yaml]
chapter_case:
  ros__parameters:
    max_evaluations: 80          # per fitted variant, at most (about 1 s each on 2 cores)
    # The report's "before" is the first variant, its "after" the last.
    variants: [chapter_model, noise_floor, thin_membrane, thin_membrane_noise_floor,
               electrode_resistance_noise_floor, thin_membrane_noise_floor_dead_band,
               compliant_strip_loop_delay, first_order_delay, first_order_delay_all,
               small_capacitance_loop_delay, simulated_rig]
    # Table 2.2 scaled by the chapter's laws (times independent of thickness), laser 2 um.
    chapter_model: {parameters_file: config/materials/nafion_pt_table_2_2.yaml,
                    laser_noise_m: 2.0e-6}
    # The sensor and electronics noise the chapter names at 100-500 um [m].
    noise_floor: {parameters_file: config/materials/nafion_pt_table_2_2.yaml,
                  laser_noise_m: [1.0e-6, 1.0e-4]}
    # Ion transport through a thinner membrane: C_EM (0.7 / 0.2)^n times faster.
    thin_membrane: {parameters_file: config/materials/nafion_pt_table_2_2.yaml,
                    laser_noise_m: 2.0e-6, transport_thickness_exponent: [0.0, 2.5]}
    thin_membrane_noise_floor: {parameters_file: config/materials/nafion_pt_table_2_2.yaml,
                                laser_noise_m: [1.0e-6, 1.0e-4],
                                transport_thickness_exponent: [0.0, 2.5]}
    # The rival: the strip's electrodes conduct better than Table 2.2's R_S [ohm/square]
    # (the thin strip's current is limited by its electrodes: R_e = 63 ohm against 3-10 ohm
    # through the polymer), with the same noise floor.
    electrode_resistance_noise_floor: {parameters_file: config/materials/nafion_pt_table_2_2.yaml,
                                       laser_noise_m: [1.0e-6, 1.0e-4],
                                       R_S_ohm_per_square: [2.0, 40.0]}
    # A dead band between the driver and the strip [V] (a driver stage that passes nothing
    # below its threshold, or an overpotential at the clamp contacts): less gain for small
    # commands, the nonlinearity that makes the chapter's tuned Kp and Ki fall with the target.
    thin_membrane_noise_floor_dead_band: {parameters_file: config/materials/nafion_pt_table_2_2.yaml,
                                          laser_noise_m: [1.0e-6, 1.0e-4],
                                          transport_thickness_exponent: [0.0, 2.5],
                                          dead_band_v: [0.01, 1.0]}
    # Two more on top of these three: a strip more compliant than Table 2.2's E [Pa] (free
    # deflection sees K / E only: equally a larger C_EM gain), and a delay between the strip
    # and the controller's reading [s] (the laser's averaging, a sample of computation: the
    # J cannot tell where in the loop). Better on the held-out J, worse on IFT's trends: not
    # the default (docs/chapter-case.md section 2b).
    compliant_strip_loop_delay: {parameters_file: config/materials/nafion_pt_table_2_2.yaml,
                                 laser_noise_m: [1.0e-6, 1.0e-4],
                                 transport_thickness_exponent: [0.0, 2.5],
                                 dead_band_v: [0.01, 1.0], E_Pa: [5.0e+7, 5.0e+8],
                                 sensor_delay_s: [0.0, 0.5]}
    # The yardstick, not an IPMC: a strip with one time constant [s] and a static gain
    # [m/V] behind the rig's driver limit and a dead band, read after a delay [s] with
    # white noise [m] (ipmc_sim/devices/first_order.py). Fitted on Table 2.3 as the
    # others, then on all 24 J (nothing held out): what a plant of that shape can reach at
    # best, and which runs none reproduces (docs/chapter-case.md section 2c).
    first_order_delay: {plant_model: first_order_delay, gain_m_per_v: [2.0e-4, 2.0e-2],
                        time_constant_s: [0.05, 20.0], dead_band_v: [0.01, 1.0],
                        laser_noise_m: [1.0e-6, 1.0e-4], sensor_delay_s: [0.0, 0.5]}
    first_order_delay_all: {plant_model: first_order_delay, fit_on: all,
                            gain_m_per_v: [2.0e-4, 2.0e-2], time_constant_s: [0.05, 20.0],
                            dead_band_v: [0.01, 1.0], laser_noise_m: [1.0e-6, 1.0e-4],
                            sensor_delay_s: [0.0, 0.5]}
    # The IPMC moved toward the yardstick (section 2c, fitted in scratch and rounded into
    # the model file): a capacitance 0.021 times the 1/t law's, C_EM at its 1 V values with
    # K x 1.30, a 0.36 V band and a 0.20 s delay (in the file), 30 um. Better held out, but
    # IFT on it loses the falling Kp: not the default.
    small_capacitance_loop_delay: {parameters_file: config/materials/nafion_pt_small_capacitance_candidate.yaml,
                                   laser_noise_m: 3.0e-5}
    # The default rig of config/simulated_rig.yaml (the dead-band fit above, rounded): n 0.90,
    # 48 um, 0.27 V.
    simulated_rig: {}
