# Fault catalog following the RflySimSaT paper (Section V, Tables VII-VIII) and the public
# RFlySimSafe failure data set (readme of Quad/QuadFailureDataSet{HITL,SITL}).
# Where the two disagree with the 2022 model code (123542, 123543, 123456, 123458) this catalog
# follows the paper and the data set; see rflysim-2022-code.yaml for the model code's mapping.
#
# Parameter packing: one ID slot carries two floats, a repeated ID two more; `params` lists
# the floats in the order the ID carries them. FMEA O/D ratings are Table VIII of the paper
# (FS-X450) where the failure mode matches, otherwise left to the campaign.
name: rflysim-default
description: RflySimSaT paper + public RFlySimSafe data set (default)
source: RflySimSaT paper Tables VII-VIII; RFlySimSafe data set readme; shared/spec/faults.md
entries:
  - id: 123450
    name: Motor fault
    subsystem: power
    kind: motor_efficiency
    decoder: {motor_factors: {unlisted: nominal}}
    params:
      - {name: efficiency_1..8, unit: "1", doc: "health factor of motor i in motor order, 0 = stopped, 1 = nominal; unlisted motors stay nominal (data set 1,0.8 = motor 1 at 1.0, motor 2 at 0.8; RT004 0 = motor 1 stopped)"}
    penalty_k: 0.9
    fmea: {component: Motor, failure_mode: Loss of efficiency, occurrence: 3, detection: 4}
    notes: "An efficiency of 0 is the paper's 'motor stop' (Table VIII circuit failure: O 3, D 4)."
  - id: 123451
    name: Propeller fault
    subsystem: power
    kind: prop_damage
    decoder: {motor_factors: {unlisted: zero, count: 4}}
    params:
      - {name: factor_1..4, unit: "1", doc: "speed factor of rotor i (thrust scales with its square); rotors not given are 0, as in RflySim's model"}
    penalty_k: 0.9
    fmea: {component: Propeller, failure_mode: Blade damage}
    notes: "RflySim applies the factors to props 1-4 regardless of slot count: one slot leaves props 3 and 4 dead."
  - id: 123452
    name: Battery custom hover time
    subsystem: battery
    kind: battery_custom_hover_time
    decoder: {scalar: {}}
    params:
      - {name: minutes, unit: min, doc: "endurance at hover; the voltage follows the discharge curve"}
    penalty_k: 0.6
    fmea: {component: Battery, failure_mode: Reduced endurance}
  - id: 123453
    name: Battery power off
    subsystem: battery
    kind: battery_power_off
    decoder: no_params
    params: []
    penalty_k: 0.9
    fmea: {component: Battery, failure_mode: Battery failure, occurrence: 2, detection: 5}
    px4_failure: [100, 1, 0]
  - id: 123454
    name: Battery low voltage
    subsystem: battery
    kind: battery_low_voltage
    decoder: {scalar: {clamp: [0, 1]}}
    params:
      - {name: ratio, unit: "1", doc: "remaining cell voltage ratio, clamped to [0, 1]: cell voltage = 4.2 V x ratio"}
    penalty_k: 0.9
    fmea: {component: Battery, failure_mode: Low voltage, occurrence: 3, detection: 3}
  - id: 123455
    name: Battery low capacity
    subsystem: battery
    kind: battery_low_capacity
    decoder: {scalar: {clamp: [0, 1]}}
    params:
      - {name: ratio, unit: "1", doc: "remaining capacity ratio: endurance scaled by it"}
    penalty_k: 0.6
    fmea: {component: Battery, failure_mode: Low capacity}
  - id: 123456
    name: Load drop
    subsystem: load
    kind: load_drop
    decoder: {scalar: {clamp: [0, 0.95]}}
    params:
      - {name: fraction, unit: "1", doc: "fraction of the vehicle mass dropped at once, clamped to [0, 0.95]"}
    penalty_k: 0.6
    fmea: {component: Payload, failure_mode: Payload drop}
    notes: "The data set readme calls it 'Load Leak' (ST016, 1.5 clamps to 0.95); the model block is LoadFall."
  - id: 123457
    name: Load shift
    subsystem: load
    kind: load_shift
    decoder: load_shift
    params:
      - {name: fraction, unit: "1", doc: "moved mass fraction, clamped to [0, 0.95]"}
      - {name: offset_x, unit: arm lengths, doc: "load offset along body x"}
      - {name: offset_y, unit: arm lengths, doc: "load offset along body y"}
      - {name: offset_z, unit: arm lengths, doc: "load offset along body z (needs the ID twice)"}
    penalty_k: 0.6
    fmea: {component: Payload, failure_mode: Load shift}
  - id: 123458
    name: Load leak
    subsystem: load
    kind: load_leak
    decoder: load_leak
    params:
      - {name: fraction, unit: "1", doc: "leaking mass fraction, clamped to [0, 0.99]"}
      - {name: rate, unit: 1/s, doc: "fraction of that mass lost per second"}
    penalty_k: 0.6
    fmea: {component: Payload, failure_mode: Load leak}
    notes: "The data set readme calls it 'Load Drift' (ST017, ST018)."
  - id: 123459
    name: Constant wind
    subsystem: wind
    kind: wind_constant
    decoder: wind_ned
    params:
      - {name: wind_n, unit: m/s, doc: "wind velocity north"}
      - {name: wind_e, unit: m/s, doc: "wind velocity east"}
      - {name: wind_d, unit: m/s, doc: "wind velocity down (needs the ID twice: 123459,123459,3,4,5)"}
    penalty_k: 0.6
    fmea: {component: Environment, failure_mode: Constant wind}
  - id: 123540
    name: Gust wind
    subsystem: wind
    kind: wind_gust
    decoder: gust
    params:
      - {name: peak, unit: m/s, doc: "peak gust speed"}
      - {name: gusts_per_min, unit: 1/min, doc: "gust frequency (period 60/p2 s), at least 1"}
    penalty_k: 0.6
    fmea: {component: Environment, failure_mode: Gust interference, occurrence: 4, detection: 1}
  - id: 123541
    name: Dryden turbulence
    subsystem: wind
    kind: wind_turbulence
    decoder: {scalar: {}}
    params:
      - {name: scale, unit: "1", doc: "scale on the Dryden output (base intensity 3 m/s at 6 m)"}
    penalty_k: 0.6
    fmea: {component: Environment, failure_mode: Atmospheric turbulence, occurrence: 2, detection: 1}
  - id: 123542
    name: Turbulent wind
    subsystem: wind
    kind: wind_turbulence
    decoder: {scalar: {}}
    params:
      - {name: scale, unit: "1", doc: "turbulence scale (data set ST021: 5)"}
    penalty_k: 0.6
    fmea: {component: Environment, failure_mode: Atmospheric turbulence, occurrence: 2, detection: 1}
    notes: "The data set readme's 'Turbulent Wind'; the 2022 model code implements wind shear here."
  - id: 123543
    name: Accelerometer bias
    subsystem: sensor
    kind: accel_bias
    decoder: vector3
    params:
      - {name: bias_x, unit: m/s^2, doc: "constant offset on body x (paper RT002: 40)"}
      - {name: bias_y, unit: m/s^2, doc: "constant offset on body y"}
      - {name: bias_z, unit: m/s^2, doc: "constant offset on body z (needs the ID twice)"}
    penalty_k: 0.6
    fmea: {component: IMU, failure_mode: Large bias, occurrence: 4, detection: 3}
    notes: "The paper's 1E297; the 2022 model code uses 123543 for airspeed noise."
  - id: 123544
    name: Accelerometer noise
    subsystem: sensor
    kind: accel_noise
    decoder: noise_gain_or_gaussian
    params:
      - {name: gain | mean_x, unit: 1 | m/s^2, doc: "one float: RflySim noise gain (data set 5, 15, 30); two: mean and variance on x (paper RT001: 0, 50)"}
      - {name: variance_x, unit: m^2/s^4, doc: "variance of the additive Gaussian noise on x; six floats give means x y z then variances x y z"}
    penalty_k: 0.6
    fmea: {component: IMU, failure_mode: Large noise, occurrence: 4, detection: 3}
  - id: 123545
    name: Gyroscope noise
    subsystem: sensor
    kind: gyro_noise
    decoder: noise_gain_or_gaussian
    params:
      - {name: gain | mean_x, unit: 1 | rad/s, doc: "one float: RflySim noise gain (data set 5, 15, 30); two: mean and variance on x (paper RT003: 0, 5)"}
      - {name: variance_x, unit: rad^2/s^2, doc: "variance of the additive Gaussian noise on x; six floats give means x y z then variances x y z"}
    penalty_k: 0.6
    fmea: {component: IMU, failure_mode: Large noise, occurrence: 4, detection: 3}
  - id: 123546
    name: Magnetometer noise
    subsystem: sensor
    kind: mag_noise
    decoder: {scalar: {}}
    params:
      - {name: gain, unit: "1", doc: "noise gain: amplitude scaled by (0.2 + 0.8 gain)/0.2 (data set 10, 30)"}
    penalty_k: 0.6
    fmea: {component: Magnetometer, failure_mode: Large noise}
  - id: 123547
    name: Barometer fault
    subsystem: sensor
    kind: baro_noise
    decoder: {scalar: {}}
    params:
      - {name: coefficient, unit: "1", doc: "adds coefficient x 1/2 rho V^2 (Pa) to the static pressure"}
    penalty_k: 0.6
    fmea: {component: Barometer, failure_mode: Altitude error}
  - id: 123548
    name: GPS fault
    subsystem: gps
    kind: gps_noise
    decoder: {gps_rflysim: {nominal_fix_type: 3, nominal_satellites: 10}}
    params:
      - {name: gain, unit: "1", doc: "position noise gain: amplitude scaled by (0.3 + 0.7 gain)/0.3 (data set 20, 50, 150)"}
      - {name: fix_type, unit: "1", doc: "reported fix type, 0/1 none, 2 2D, 3 3D (nominal 3)"}
      - {name: satellites, unit: "1", doc: "satellites visible (nominal 10; data set 'search star' 5 and 0); needs the ID twice"}
    penalty_k: 0.6
    fmea: {component: GPS, failure_mode: Electromagnetic interference, occurrence: 4, detection: 4}
    fmea_by_effect:
      gps_degraded: {component: GPS, failure_mode: Satellite search failed, occurrence: 2, detection: 2}
    px4_failure: [4, 1, 0]
    notes: "px4_failure (GPS OFF) applies to the satellite-search failure only; noise has no PX4 equivalent."
