# The chapter's IFT rig as a model file: Nafion-Pt, Table 2.2 (chapter, identified on
# 24 x 10 x 0.7 mm) with the thickness law, and the rig's driver dead band, both fitted on
# the chapter's own closed-loop J (issue 11, docs/chapter-case.md section 2a): C_EM runs
# (0.7 mm / t)^0.90 times faster on a strip of thickness t (3.1 times on the 0.2 mm
# strip) at the same static gain, and the strip sees 0 V within +-0.27 V of the driver's
# output (|V| - 0.27 V beyond). Everything else is Table 2.2 as printed. The rig and
# simulate apply the band; calibrate --initial holds it.
#   ros2_ws/run.sh ipmc_control chapter_case --config config/chapter_case.yaml --out DIR
transport_thickness_exponent: 0.90   # n [-]; 0 is the chapter's model
augmentations:
  - name: driver_dead_band
    parameters: {width_v: 0.27}      # V, half-width of the band
description: Nafion-Pt IPMC, Table 2.2 with the thickness law and the driver dead band fitted on the chapter's 0.2 mm rig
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
E_Pa: 1.757e+8                     # Young's modulus [Pa]
identified_voltage_max_V: 3.0      # Table 2.2 was identified on 1-3 V steps [V]

# The sample the parameters were identified on. The chapter does not give its clamped
# length; 5 mm is assumed, as for its other samples of the same material (section 2.2.4).
identification_geometry:
  length_total_m: 0.024
  length_clamped_m: 0.005
  width_m: 0.010
  thickness_m: 0.0007
