# RflySim "classic" F450 parameter set: the older motor set of the RflySim Init templates
# (Quan Quan, Introduction to Multicopter Design and Control; ModelParam_motorCr = 1148,
# motorWb = -141.4) at the mass that reproduces the public RFlySimSafe SITL/HITL data set:
# m = 1.515 kg gives hover u = 0.628 (data set: hover PWM 1627 us => u = 0.627), and Cd = 0.055
# gives the data set's 15 m power-off impact of 13.38 m/s. The templates use m = 1.4 kg.
name: rflysim-classic-f450
description: RflySim classic F450 (older motor set) at the data set's m = 1.515 kg
layout: quad_x
mass_kg: 1.515
inertia_kg_m2: [0.0211, 0.0219, 0.0366]
arm_length_m: 0.225
rotors:
  - {id: 1, angle_deg: 45,  spin: ccw}
  - {id: 2, angle_deg: 225, spin: ccw}
  - {id: 3, angle_deg: 315, spin: cw}
  - {id: 4, angle_deg: 135, spin: cw}
motor:
  model: affine_speed_first_order
  cr_rad_s: 1148.0
  wb_rad_s: -141.4
  time_constant_s: 0.02
  min_throttle: 0.05
  max_throttle: 0.95
  rotor_inertia_kg_m2: 1.287e-4
propeller:
  ct_n_per_rad2_s2: 1.105e-5
  cm_nm_per_rad2_s2: 1.779e-7
aero:
  body_drag: {model: quadratic, cd: [0.055, 0.055, 0.055]}
  aero_center_below_cg_m: 0.12            # RFlySimSafe Init.m (the templates use 0)
  rotational_drag: {model: quadratic, ccm: [0.0035, 0.0039, 0.0034]}
battery:                                  # the battery block of RFlySimSafe Init.m
  model: rflysim_normalised
  hover_minutes: 18
  hover_throttle: 0.609
  aux_current_norm: 0.5
