# Feisi (Zhuoyi) FS-X450, the vehicle of the paper's FMEA (Table VIII). Identified model:
# RflySim/RflySimModel FEISI-X450/Model_Params.m + FX450_model.slx. Product sheet (RflySim Docs
# B/1.5x450.md): 450 mm wheelbase, 6S 6000 mAh 862 g battery, 2062 g all-up, +1000 g payload,
# max climb/descent 2 m/s, max horizontal 8 m/s, 30 min endurance; QGC airframe "DJI F450 w/ DJI ESCs".
# Derived: hover u = 0.272, thrust/weight 2.66, terminal velocity 36.2 m/s.
name: feisi-fs-x450
description: Feisi FS-X450 (identified model, indoor real-flight mass)
layout: quad_x
mass_kg: 1.8446                 # indoor real-flight mass in Model_Params.m (sheet: 2.062 kg)
inertia_kg_m2: [0.01850, 0.02030, 0.03223]
arm_length_m: 0.225
rotors:
  - {id: 1, angle_deg: 45,  spin: ccw}
  - {id: 2, angle_deg: 225, spin: ccw}
  - {id: 3, angle_deg: 315, spin: cw}
  - {id: 4, angle_deg: 135, spin: cw}
motor:
  model: static_linear_thrust
  aT_n: 10.3223
  bT_n: 1.7118
  aM_nm: 0.478857985732115
  bM_nm: -0.056556026938551     # same aM/bM wiring caveat as the FS-X200
  speed_poly_rad_s: [-181.3988338293334, -458.9750663718388, 1452.124200290536]
  min_throttle: 0.05
  max_throttle: 1.0
  time_constant_s: 0.0
  rotor_inertia_kg_m2: 0.0
aero:
  body_drag: {model: linear, cd: [0.2325, 0.2333, 0.5]}
  aero_center_below_cg_m: 0.0
  rotational_drag: {model: linear, ccm: [0.0097, 0.0085, 0.0046]}
battery: {model: equivalent_circuit, cells: 6, capacity_mah: 6000}   # 862 g, part of mass_kg
