# A candidate for the chapter's IFT rig, not the default (issue 11, docs/chapter-case.md
# section 2b): the default rig's model file (nafion_pt_chapter_rig.yaml) with two more
# changes, fitted with it on Table 2.3's J (chapter_case variant compliant_strip_loop_delay,
# rounded): a more compliant strip (E 0.14 GPa against Table 2.2's 0.176; free deflection
# sees K / E only) and a 0.20 s delay of the reading; n 1.00 and the 0.27 V dead band. It
# needs laser_noise_m 3.0e-5 (the same fit). Better on section 2.4.6's held-out J, worse
# on IFT's trends across noise seeds (config/rig_study_seeds.yaml).
transport_thickness_exponent: 1.00   # n [-]; 0 is the chapter's model
augmentations:
  - name: driver_dead_band
    parameters: {width_v: 0.27}      # V, half-width of the band
  - name: sensor_delay
    parameters: {delay_s: 0.20}      # s, the laser reading's lag behind the strip
description: Nafion-Pt IPMC, the chapter rig's model file with a lower E and a loop delay (a candidate)
units: SI (ohm, A, V, F, Pa, s, m)

R_S_ohm_per_square: 21.12          # electrode sheet resistance R_S [ohm/square]
a_A_per_V3: 8.84e-4                # steady current I_ss = a V^3 [A/V^3] (identification sample)
rho_s_ohm_m: {slope: -4.3983, intercept: 15.446}   # slow-charge resistivity [ohm m]
rho_f_ohm_m: {slope: -1.2561, intercept: 4.4083}   # fast-charge resistivity [ohm m]
eps_s_F_per_m: {slope: 0.4420, intercept: 0.3993}  # slow-charge permittivity [F/m]
eps_f_F_per_m: {slope: 0.1981, intercept: 0.5078}  # fast-charge permittivity [F/m]
K: {slope: -9434.0, intercept: 74869.0}            # C_EM gain [Pa/s per A/m]
Z_per_s: {slope: 0.1431, intercept: 4.3595}        # C_EM zero [1/s]
P1_per_s: {slope: 2.8180, intercept: 7.7198}       # C_EM s-coefficient of the poles [1/s]
P2_per_s2: {slope: -0.0321, intercept: 0.4499}     # C_EM constant of the poles [1/s^2]
E_Pa: 1.40e+8                      # Young's modulus [Pa] (Table 2.2: 1.757e+8)
identified_voltage_max_V: 3.0      # Table 2.2 was identified on 1-3 V steps [V]

# The sample the parameters were identified on. The chapter does not give its clamped
# length; 5 mm is assumed, as for its other samples of the same material (section 2.2.4).
identification_geometry:
  length_total_m: 0.024
  length_clamped_m: 0.005
  width_m: 0.010
  thickness_m: 0.0007
