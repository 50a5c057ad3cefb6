# Feisi (Zhuoyi) FS-X200, the paper's test vehicle (Table VII). Identified model:
# RflySim/RflySimModel FEISI-X200/Model_Params.m + FX200_model.slx (thrust and torque static-linear
# in the normalised command, linear drag, no motor lag). Product sheet (RflySim Docs B/1.2x200.md):
# 200 mm wheelbase, 4S 5300 mAh 469 g battery, 1049 g all-up, max climb/descent 2 m/s,
# max horizontal 10 m/s, 20 min endurance. Derived: hover u = 0.277, thrust/weight 2.17.
name: feisi-fs-x200
description: Feisi FS-X200 (identified model, indoor real-flight mass)
layout: quad_x
mass_kg: 1.0192                 # indoor real-flight mass in Model_Params.m (sheet: 1.049 kg)
inertia_kg_m2: [0.004045449016934, 0.005687196910089, 0.006354207817261]
arm_length_m: 0.1               # 200 mm motor-to-motor diagonal
rotors:
  - {id: 1, angle_deg: 45,  spin: ccw}
  - {id: 2, angle_deg: 225, spin: ccw}
  - {id: 3, angle_deg: 315, spin: cw}
  - {id: 4, angle_deg: 135, spin: cw}
motor:
  model: static_linear_thrust   # per rotor T = aT*u + bT (N), Q = aM*u + bM (N m), 0 below min_throttle
  aT_n: 4.0568
  bT_n: 1.3730                  # offset: the fit holds in the flight range only (T(0) != 0)
  aM_nm: 0.1094                 # "missing data, estimated" in Model_Params.m
  bM_nm: -0.0215                # FX200_model.slx wires aM where bM is expected; the .m value is kept
  speed_poly_rad_s: [-4118.343297683820, 4781.004884547388, 2036.261688260036]   # w = w1 u^3 + w2 u^2 + w3 u
  min_throttle: 0.05
  max_throttle: 1.0
  time_constant_s: 0.0
  rotor_inertia_kg_m2: 0.0
aero:
  body_drag: {model: linear, cd: [0.3684, 0.3274, 0.5]}           # F = -Cd .* v_b, N/(m/s)
  aero_center_below_cg_m: 0.0
  rotational_drag: {model: linear, ccm: [0.0062, 0.0048, 0.0051]} # M = -CCm .* w
battery: {model: equivalent_circuit, cells: 4, capacity_mah: 5300}   # 469 g, part of mass_kg
