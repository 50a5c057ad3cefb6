# The twin matrix: 100 cases (50 fault settings × a hover and a moving mission) to measure how
# far the built-in autopilot's verdicts match PX4 SITL's on the same vehicle model, faults and
# seed. Designed for `rflysat run campaigns/twin-matrix.yaml --twin --px4 ../shared/px4-sitl`
# (docs/twin.md gives the measured agreement); without --twin it is an ordinary SIL campaign.
#
# Vehicle: the RflySim classic F450 (1.515 kg), the closest shipped frame to the airframe PX4
# flies as (none_iris, 1.5 kg quad X, PX4's default gains). Every sequence waits 8 s before
# arming (PX4's estimator must converge first), so both autopilots fly the same timeline. Each
# fault acts from t = 30 s (onset at_s), about 10 s after the take-off to 10 m: in the hover the
# vehicle is holding station, in the mission it is flying towards a point 80 m north.
# Magnitudes span "hardly noticeable" to "certain loss": the matrix was written before any
# flight and is not adjusted to a result.
name: Twin matrix, built-in autopilot against PX4 SITL (100 cases)
id: twin-matrix
description: >
  Classic F450, wait 8 s, arm, take off to 10 m; hover, or fly towards (80, 0, -10) m; the
  fault acts from 30 s; the flight ends at 45 s. Motor efficiency per motor, accelerometer and
  gyroscope noise and bias over several magnitudes, GPS loss and noise, battery faults,
  magnetometer and barometer noise, wind and gusts, and no fault.

requirements:
  - {id: TW-1, text: "The built-in autopilot reaches PX4's fall / no-fall verdict on the same case."}

defaults:
  mode: sil
  catalog: rflysim-default
  seed: 1
  max_time_s: 50

frames: [rflysim-classic-f450]

faults:
  # Motor efficiency (command scale 0-1), one motor at a time over the range, then pairs.
  m1_000: {kind: motor_efficiency, with: {efficiency: [0.0, 1, 1, 1]}, onset: {at_s: 30}}
  m1_020: {kind: motor_efficiency, with: {efficiency: [0.2, 1, 1, 1]}, onset: {at_s: 30}}
  m1_040: {kind: motor_efficiency, with: {efficiency: [0.4, 1, 1, 1]}, onset: {at_s: 30}}
  m1_050: {kind: motor_efficiency, with: {efficiency: [0.5, 1, 1, 1]}, onset: {at_s: 30}}
  m1_060: {kind: motor_efficiency, with: {efficiency: [0.6, 1, 1, 1]}, onset: {at_s: 30}}
  m1_070: {kind: motor_efficiency, with: {efficiency: [0.7, 1, 1, 1]}, onset: {at_s: 30}}
  m1_080: {kind: motor_efficiency, with: {efficiency: [0.8, 1, 1, 1]}, onset: {at_s: 30}}
  m1_090: {kind: motor_efficiency, with: {efficiency: [0.9, 1, 1, 1]}, onset: {at_s: 30}}
  m2_030: {kind: motor_efficiency, with: {efficiency: [1, 0.3, 1, 1]}, onset: {at_s: 30}}
  m2_065: {kind: motor_efficiency, with: {efficiency: [1, 0.65, 1, 1]}, onset: {at_s: 30}}
  m3_050: {kind: motor_efficiency, with: {efficiency: [1, 1, 0.5, 1]}, onset: {at_s: 30}}
  m4_075: {kind: motor_efficiency, with: {efficiency: [1, 1, 1, 0.75]}, onset: {at_s: 30}}
  m12_070: {kind: motor_efficiency, with: {efficiency: [0.7, 0.7, 1, 1]}, onset: {at_s: 30}}
  all_085: {kind: motor_efficiency, with: {efficiency: [0.85, 0.85, 0.85, 0.85]}, onset: {at_s: 30}}
  # Accelerometer: additive Gaussian noise on x (variance (m/s^2)^2), RflySim's noise gain, bias.
  acc_n001: {kind: accel_noise, with: {mean: [0, 0, 0], variance: [1, 0, 0]}, onset: {at_s: 30}}
  acc_n010: {kind: accel_noise, with: {mean: [0, 0, 0], variance: [10, 0, 0]}, onset: {at_s: 30}}
  acc_n050: {kind: accel_noise, with: {mean: [0, 0, 0], variance: [50, 0, 0]}, onset: {at_s: 30}}
  acc_n200: {kind: accel_noise, with: {mean: [0, 0, 0], variance: [200, 200, 200]}, onset: {at_s: 30}}
  acc_g10: {kind: accel_noise, with: {gain: 10}, onset: {at_s: 30}}
  acc_g30: {kind: accel_noise, with: {gain: 30}, onset: {at_s: 30}}
  acc_bx02: {kind: accel_bias, with: {bias_mps2: [2, 0, 0]}, onset: {at_s: 30}}
  acc_bx10: {kind: accel_bias, with: {bias_mps2: [10, 0, 0]}, onset: {at_s: 30}}
  acc_bx40: {kind: accel_bias, with: {bias_mps2: [40, 0, 0]}, onset: {at_s: 30}}
  acc_bz05: {kind: accel_bias, with: {bias_mps2: [0, 0, 5]}, onset: {at_s: 30}}
  # Gyroscope: additive Gaussian noise on all axes (variance (rad/s)^2), noise gain, bias.
  gyr_n001: {kind: gyro_noise, with: {mean: [0, 0, 0], variance: [0.01, 0.01, 0.01]}, onset: {at_s: 30}}
  gyr_n010: {kind: gyro_noise, with: {mean: [0, 0, 0], variance: [0.1, 0.1, 0.1]}, onset: {at_s: 30}}
  gyr_n100: {kind: gyro_noise, with: {mean: [0, 0, 0], variance: [1, 1, 1]}, onset: {at_s: 30}}
  gyr_n500: {kind: gyro_noise, with: {mean: [0, 0, 0], variance: [5, 5, 5]}, onset: {at_s: 30}}
  gyr_g15: {kind: gyro_noise, with: {gain: 15}, onset: {at_s: 30}}
  gyr_bx005: {kind: gyro_bias, with: {bias_radps: [0.05, 0, 0]}, onset: {at_s: 30}}
  gyr_bx020: {kind: gyro_bias, with: {bias_radps: [0.2, 0, 0]}, onset: {at_s: 30}}
  gyr_bx050: {kind: gyro_bias, with: {bias_radps: [0.5, 0, 0]}, onset: {at_s: 30}}
  gyr_bz050: {kind: gyro_bias, with: {bias_radps: [0, 0, 0.5]}, onset: {at_s: 30}}
  # GPS: loss of fix, 2D fix, position noise gain.
  gps_nofix: {kind: gps_degraded, with: {fix_type: 0, satellites: 3}, onset: {at_s: 30}}
  gps_2d: {kind: gps_degraded, with: {fix_type: 2, satellites: 5}, onset: {at_s: 30}}
  gps_g20: {kind: gps_noise, with: {gain: 20}, onset: {at_s: 30}}
  gps_g50: {kind: gps_noise, with: {gain: 50}, onset: {at_s: 30}}
  gps_g150: {kind: gps_noise, with: {gain: 150}, onset: {at_s: 30}}
  # Battery (simulator side: the motors see it).
  bat_v080: {kind: battery_low_voltage, with: {ratio: 0.8}, onset: {at_s: 30}}
  bat_v050: {kind: battery_low_voltage, with: {ratio: 0.5}, onset: {at_s: 30}}
  bat_cap010: {kind: battery_low_capacity, with: {ratio: 0.1}, onset: {at_s: 30}}
  bat_off: {kind: battery_power_off, onset: {at_s: 30}}
  # Wind (air velocity NED), gusts, turbulence.
  wind_03: {kind: wind_constant, with: {wind_ned_mps: [0, 3, 0]}, onset: {at_s: 30}}
  wind_08: {kind: wind_constant, with: {wind_ned_mps: [6, 5.3, 0]}, onset: {at_s: 30}}
  gust_05: {kind: wind_gust, with: {peak_mps: 5, gusts_per_min: 20}, onset: {at_s: 30}}
  gust_12: {kind: wind_gust, with: {peak_mps: 12, gusts_per_min: 30}, onset: {at_s: 30}}
  turb_2: {kind: wind_turbulence, with: {scale: 2}, onset: {at_s: 30}}
  # Magnetometer and barometer.
  mag_g30: {kind: mag_noise, with: {gain: 30}, onset: {at_s: 30}}
  baro_2m: {kind: baro_noise, with: {amplitude_m: 2}, onset: {at_s: 30}}

sequences:
  hover:
    - wait: {s: 8}
    - arm
    - takeoff: {alt_m: 10}
    - wait: {s: 37}                 # end at 45 s
  mission:
    - wait: {s: 8}
    - arm
    - takeoff: {alt_m: 10}
    - wait_until: {condition: {altitude_above: {alt_m: 9}}, timeout_s: 20}
    - goto: {ned_m: [80, 0, -10]}
    - wait_until: {condition: {time_at_least: {t_s: 45}}, timeout_s: 40}

matrix:
  frames: [rflysim-classic-f450]
  faults: [m1_000, m1_020, m1_040, m1_050, m1_060, m1_070, m1_080, m1_090, m2_030, m2_065,
           m3_050, m4_075, m12_070, all_085,
           acc_n001, acc_n010, acc_n050, acc_n200, acc_g10, acc_g30,
           acc_bx02, acc_bx10, acc_bx40, acc_bz05,
           gyr_n001, gyr_n010, gyr_n100, gyr_n500, gyr_g15,
           gyr_bx005, gyr_bx020, gyr_bx050, gyr_bz050,
           gps_nofix, gps_2d, gps_g20, gps_g50, gps_g150,
           bat_v080, bat_v050, bat_cap010, bat_off,
           wind_03, wind_08, gust_05, gust_12, turb_2,
           mag_g30, baro_2m, []]
  sequences: [hover, mission]
  traces: [TW-1]

gates:
  no_fall: true
