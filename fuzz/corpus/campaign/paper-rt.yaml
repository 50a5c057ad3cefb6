# The RflySimSaT paper's four HIL fault cases (Section V, Table VII), frame FS-X200, with the
# safety analysis parameters of Table VI (Changsha population densities, mitigation factors,
# ELOS parameters). Common sequence: arm at 0 s, take off and hover at 1 m from 1 s, inject the
# fault, end. Inject/end times: RT001 8/30 s, RT002 17/25 s, RT003 16/28 s, RT004 17/21 s.
name: RflySimSaT paper, Table VII (FS-X200)
id: paper-rt
description: >
  Accelerometer x Gaussian noise, accelerometer x bias, gyroscope Gaussian noise and a motor #1
  stop on the Feisi FS-X200, assessed with profust (Eq. 2) and the ELOS analysis of Eq. 5-6.

requirements:
  - {id: REQ-1, text: "A single sensor fault must not make the vehicle fall.", gates: [no_fall], hazards: [HAZ-1]}
  - {id: REQ-2, text: "A single motor failure must not cause a fatality rate above 1e-7 per flight hour.", hazards: [HAZ-2]}
hazards:
  - {id: HAZ-1, text: "Loss of attitude control after an IMU fault leads to a ground impact."}
  - {id: HAZ-2, text: "Loss of thrust after a motor failure leads to a ground impact."}

defaults:
  mode: sil
  catalog: rflysim-default
  seed: 1
  max_time_s: 40

frames: [feisi-fs-x200]

faults:
  accel_x_gaussian:                 # RT001: mean 0, variance 50 (m/s^2)^2 on x
    id: 1E298
    params: [0, 50]
    traces: [REQ-1, HAZ-1]
  accel_x_bias:                     # RT002: x bias 40 m/s^2 (the paper's catalog: accel_bias)
    id: 1E297
    params: [40]
    traces: [REQ-1, HAZ-1]
  gyro_x_gaussian:                  # RT003: mean 0, variance 5 (rad/s)^2; the paper names no axis: all three
    kind: gyro_noise                # the catalog's 1E299 decodes (mean, variance) onto x only
    name: "1E299 gyroscope Gaussian noise"
    with: {mean: [0, 0, 0], variance: [5, 5, 5]}
    fmea: {component: IMU, failure_mode: Large noise, occurrence: 4, detection: 3}   # Table VIII
    traces: [REQ-1, HAZ-1]
  motor1_stop:                      # RT004: motor 1 efficiency 0, others nominal
    id: 1E23A
    params: [0]
    fmea: {failure_mode: Circuit failure}   # Table VIII: motor stop and crash, O 3, D 4
    traces: [REQ-2, HAZ-2]

sequences:
  rt001:
    - arm
    - wait: {s: 1}
    - takeoff: {alt_m: 1}
    - wait: {s: 7}                  # inject at 8 s
    - inject: {fault: accel_x_gaussian}
    - wait: {s: 22}                 # end at 30 s
  rt002:
    - arm
    - wait: {s: 1}
    - takeoff: {alt_m: 1}
    - wait: {s: 16}                 # inject at 17 s
    - inject: {fault: accel_x_bias}
    - wait: {s: 8}                  # end at 25 s
  rt003:
    - arm
    - wait: {s: 1}
    - takeoff: {alt_m: 1}
    - wait: {s: 15}                 # inject at 16 s
    - inject: {fault: gyro_x_gaussian}
    - wait: {s: 12}                 # end at 28 s
  rt004:
    - arm
    - wait: {s: 1}
    - takeoff: {alt_m: 1}
    - wait: {s: 16}                 # inject at 17 s
    - inject: {fault: motor1_stop}
    - wait: {s: 4}                  # end at 21 s

cases:
  - {id: RT001, frame: feisi-fs-x200, faults: [accel_x_gaussian], sequence: rt001, seed: 1}
  - {id: RT002, frame: feisi-fs-x200, faults: [accel_x_bias], sequence: rt002, seed: 1}
  - {id: RT003, frame: feisi-fs-x200, faults: [gyro_x_gaussian], sequence: rt003, seed: 1}
  - {id: RT004, frame: feisi-fs-x200, faults: [motor1_stop], sequence: rt004, seed: 1}

population:                         # Table VI: districts of Changsha
  - {name: Yuelu, people_per_km2: 2753}
  - {name: Tianxin, people_per_km2: 11299}
  - {name: Furong, people_per_km2: 15286}
  - {name: Wangcheng, people_per_km2: 918}
  - {name: Kaifu, people_per_km2: 4385}

mitigations: [0.8, 0.6, 0.4]

elos:
  exposed_area_m2: 0.64
  penetration: 0.05
  target_fatality_rate_per_h: 1.0e-7

assessment:
  indicators:
    - {quantity: ang, axis: 0, weight: 1.0}   # Table VII: "data required: vehicle angular velocity"
  eta: 5
  fall: {rule: strict}

gates:
  forbidden_levels: [disaster]
  no_fall: true
  require_fault_effective: true
  mission_completed: true
