# A candidate for the chapter's IFT rig, not the default (issue 11, docs/chapter-case.md
# section 2c): the default rig's model file (nafion_pt_chapter_rig.yaml, n 0.90) with the
# changes a scratch fit on Table 2.3's J found, rounded: both permittivities times 0.021
# (the 0.2 mm strip's capacitance 2.3 F -> 49 mF at 1 V, so the 63 ohm electrodes charge it
# in about 3 s instead of 150 s and the strip settles as the first-order yardstick does),
# C_EM's four coefficients frozen at their 1 V values (Table 2.2's dependence is of the
# step amplitude; here it is not applied sample by sample) with K times 1.30, a 0.36 V
# dead band and a 0.20 s delay of the reading. It needs laser_noise_m 3.0e-5 (the same
# fit). Better on section 2.4.6's held-out J than the default rig; one current recording of
# the strip (a 1 V step's decay, R_e C) would confirm or refute the capacitance.
transport_thickness_exponent: 0.90   # n [-]; 0 is the chapter's model
augmentations:
  - name: driver_dead_band
    parameters: {width_v: 0.36}      # V, half-width of the band
  - name: sensor_delay
    parameters: {delay_s: 0.20}      # s, the laser reading's lag behind the strip
description: Nafion-Pt IPMC, the chapter rig's model file with a small capacitance, a voltage-independent C_EM and a loop delay (a candidate)
units: SI (ohm, A, V, F, Pa, s, m)

R_S_ohm_per_square: 21.12          # electrode sheet resistance R_S [ohm/square]
a_A_per_V3: 8.84e-4                # steady current I_ss = a V^3 [A/V^3] (identification sample)
rho_s_ohm_m: {slope: -4.3983, intercept: 15.446}   # slow-charge resistivity [ohm m]
rho_f_ohm_m: {slope: -1.2561, intercept: 4.4083}   # fast-charge resistivity [ohm m]
eps_s_F_per_m: {slope: 0.009282, intercept: 0.008385}  # Table 2.2's x 0.021 [F/m]
eps_f_F_per_m: {slope: 0.004160, intercept: 0.010664}  # Table 2.2's x 0.021 [F/m]
K: {slope: 0.0, intercept: 85066.0}                # Table 2.2's at 1 V x 1.30 [Pa/s per A/m]
Z_per_s: {slope: 0.0, intercept: 4.5026}           # Table 2.2's at 1 V [1/s]
P1_per_s: {slope: 0.0, intercept: 10.5378}         # Table 2.2's at 1 V [1/s]
P2_per_s2: {slope: 0.0, intercept: 0.4178}         # Table 2.2's at 1 V [1/s^2]
E_Pa: 1.757e+8                     # Young's modulus [Pa]
identified_voltage_max_V: 3.0      # Table 2.2 was identified on 1-3 V steps [V]

# The sample the parameters were identified on. The chapter does not give its clamped
# length; 5 mm is assumed, as for its other samples of the same material (section 2.2.4).
identification_geometry:
  length_total_m: 0.024
  length_clamped_m: 0.005
  width_m: 0.010
  thickness_m: 0.0007
