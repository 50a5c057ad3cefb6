# The 29 RFlySimSafe data-set cases flown by real PX4 SITL (v1.15.0-dev, ../shared/px4-sitl) as
# the data set's HITL rig fed its autopilot: one HIL sensor sample every 15 ms, with the HITL
# firmware's rate-loop parameters. Everything else (sequences, vehicle, faults, assessment, the
# 8 s wait before the arm) is campaigns/rflysimsafe-dataset-px4.yaml's:
#
#   rflysat run campaigns/rflysimsafe-dataset-px4-hitl.yaml --px4 ../shared/px4-sitl --jobs 1
#
# Rates: in the HITL ULogs the Pixhawk received one HIL sensor sample every 15.2 ms (65.7 Hz,
# docs/sensor-faults.md); 66.7 Hz is the nearest whole number of 1 ms physics steps (15 ms),
# and rflysat sends PX4 one HIL_SENSOR per IMU sample (src/hil/rig.rs). Parameters: the HITL
# ULogs' (PX4 1.10.0, pyulog `initial_parameters`, identical in all 29) under the names PX4 1.15
# accepts. PX4 1.15's defaults already equal them for the rate and attitude gains, tilt limit
# and EKF2 IMU noises (set anyway, so the flight does not depend on PX4's defaults); the one that
# differs is the D-term filter: the HITL firmware's MC_DTERM_CUTOFF 0 (none) is PX4 1.15's
# IMU_DGYRO_CUTOFF (default 30 Hz). IMU_GYRO_CUTOFF is not in the HITL logs: PX4's 40 Hz default
# stays (above the 33 Hz Nyquist rate here, so PX4 runs it as no filter).
name: RFlySimSafe public failure data set (29 cases) flown by PX4 SITL at the HITL rig's sensor rate
id: rflysimsafe-dataset-px4-hitl
description: >
  Wait 8 s, arm, wait 5 s, take off to 15 m, wait 15 s, (ST011-ST015: fly towards x = 250 m),
  inject the fault, then wait 10 s (ST001-ST010) or 15 s (ST011-ST029); PX4 SITL as the autopilot.
  Assessed as the reference does: East velocity, strict fall rule.

requirements:
  - {id: DS-1, text: "Reproduce the outcome (fall / no fall) of every data-set case with PX4 in the loop."}

defaults:
  mode: hil
  catalog: rflysim-default
  seed: 1
  max_time_s: 70
  rates: {rate_loop_hz: 66.7, attitude_loop_hz: 66.7}
  params: {MC_ROLLRATE_P: 0.15, MC_ROLLRATE_I: 0.2, MC_ROLLRATE_D: 0.003,
           MC_PITCHRATE_P: 0.15, MC_PITCHRATE_I: 0.2, MC_PITCHRATE_D: 0.003,
           MC_YAWRATE_P: 0.2, MC_YAWRATE_I: 0.1, MC_YAWRATE_D: 0,
           MC_ROLL_P: 6.5, MC_PITCH_P: 6.5, MC_YAW_P: 2.8, MPC_TILTMAX_AIR: 45,
           IMU_DGYRO_CUTOFF: 0, EKF2_ACC_NOISE: 0.35, EKF2_GYR_NOISE: 0.015}

frames: [rflysim-classic-f450]

sequences:
  st001: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123450,1,0.8;1,1,10"   # Power: Motor Fault (123450)
  st002: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123450,1,0.6;1,1,10"   # Power: Motor Fault (123450)
  st003: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123450,1,0.4;1,1,10"   # Power: Motor Fault (123450)
  st004: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123450,1,0.2;1,1,10"   # Power: Motor Fault (123450)
  st005: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123450,1,0;1,1,10"   # Power: Motor Fault (123450)
  st006: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123453;1,1,10"   # Battery: Battery Fault (123453)
  st007: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123454,0.5;1,1,10"   # Battery: Low Voltage (123454)
  st008: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123454,0;1,1,10"   # Battery: Low Voltage (123454)
  st009: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123455,0.5;1,1,10"   # Battery: Low Power (123455)
  st010: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123455,0;1,1,10"   # Battery: Low Power (123455)
  st011: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,3,250,0,-15;2,6,123548,123548,20,3,10;1,1,15"   # GPS: Noise Interference (123548)
  st012: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,3,250,0,-15;2,6,123548,123548,50,3,10;1,1,15"   # GPS: Noise Interference (123548)
  st013: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,3,250,0,-15;2,6,123548,123548,150,3,10;1,1,15"   # GPS: Noise Interference (123548)
  st014: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,3,250,0,-15;2,6,123548,123548,0,3,5;1,1,15"   # GPS: Search Star Fault (123548)
  st015: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,3,250,0,-15;2,6,123548,123548,0,3,0;1,1,15"   # GPS: Search Star Fault (123548)
  st016: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123456,1.5;1,1,15"   # Load: Load Leak (123456)
  st017: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123458,0.7,0.5;1,1,15"   # Load: Load Drift (123458)
  st018: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123458,1,0.5;1,1,15"   # Load: Load Drift (123458)
  st019: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123459,123459,3,4,5;1,1,15"   # Wind: Const Wind (123459)
  st020: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123540,15,30;1,1,15"   # Wind: Gust Wind (123540)
  st021: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123542,5;1,1,15"   # Wind: Turbulent Wind (123542)
  st022: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123544,5;1,1,15"   # Sensor: Accelerometer Noise Gain (123544)
  st023: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123544,15;1,1,15"   # Sensor: Accelerometer Noise Gain (123544)
  st024: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123544,30;1,1,15"   # Sensor: Accelerometer Noise Gain (123544)
  st025: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123545,5;1,1,15"   # Sensor: Gyroscope Noise Gain (123545)
  st026: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123545,15;1,1,15"   # Sensor: Gyroscope Noise Gain (123545)
  st027: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123545,30;1,1,15"   # Sensor: Gyroscope Noise Gain (123545)
  st028: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123546,10;1,1,15"   # Sensor: Magnetometer Noise Gain (123546)
  st029: "1,1,8;2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123546,30;1,1,15"   # Sensor: Magnetometer Noise Gain (123546)

cases:
  - {id: ST001, frame: rflysim-classic-f450, sequence: st001, traces: [DS-1]}
  - {id: ST002, frame: rflysim-classic-f450, sequence: st002, traces: [DS-1]}
  - {id: ST003, frame: rflysim-classic-f450, sequence: st003, traces: [DS-1]}
  - {id: ST004, frame: rflysim-classic-f450, sequence: st004, traces: [DS-1]}
  - {id: ST005, frame: rflysim-classic-f450, sequence: st005, traces: [DS-1]}
  - {id: ST006, frame: rflysim-classic-f450, sequence: st006, traces: [DS-1]}
  - {id: ST007, frame: rflysim-classic-f450, sequence: st007, traces: [DS-1]}
  - {id: ST008, frame: rflysim-classic-f450, sequence: st008, traces: [DS-1]}
  - {id: ST009, frame: rflysim-classic-f450, sequence: st009, traces: [DS-1]}
  - {id: ST010, frame: rflysim-classic-f450, sequence: st010, traces: [DS-1]}
  - {id: ST011, frame: rflysim-classic-f450, sequence: st011, traces: [DS-1]}
  - {id: ST012, frame: rflysim-classic-f450, sequence: st012, traces: [DS-1]}
  - {id: ST013, frame: rflysim-classic-f450, sequence: st013, traces: [DS-1]}
  - {id: ST014, frame: rflysim-classic-f450, sequence: st014, traces: [DS-1]}
  - {id: ST015, frame: rflysim-classic-f450, sequence: st015, traces: [DS-1]}
  - {id: ST016, frame: rflysim-classic-f450, sequence: st016, traces: [DS-1]}
  - {id: ST017, frame: rflysim-classic-f450, sequence: st017, traces: [DS-1]}
  - {id: ST018, frame: rflysim-classic-f450, sequence: st018, traces: [DS-1]}
  - {id: ST019, frame: rflysim-classic-f450, sequence: st019, traces: [DS-1]}
  - {id: ST020, frame: rflysim-classic-f450, sequence: st020, traces: [DS-1]}
  - {id: ST021, frame: rflysim-classic-f450, sequence: st021, traces: [DS-1]}
  - {id: ST022, frame: rflysim-classic-f450, sequence: st022, traces: [DS-1]}
  - {id: ST023, frame: rflysim-classic-f450, sequence: st023, traces: [DS-1]}
  - {id: ST024, frame: rflysim-classic-f450, sequence: st024, traces: [DS-1]}
  - {id: ST025, frame: rflysim-classic-f450, sequence: st025, traces: [DS-1]}
  - {id: ST026, frame: rflysim-classic-f450, sequence: st026, traces: [DS-1]}
  - {id: ST027, frame: rflysim-classic-f450, sequence: st027, traces: [DS-1]}
  - {id: ST028, frame: rflysim-classic-f450, sequence: st028, traces: [DS-1]}
  - {id: ST029, frame: rflysim-classic-f450, sequence: st029, traces: [DS-1]}

rigs:
  # PX4 SITL instances 0 and 1 (simulator ports 4560, 4561; ground-station ports 18570, 18571),
  # started by rflysat for every case: two cases fly at once.
  - {name: px4-0, transport: tcp, address: "127.0.0.1:4560", autopilot: px4, connect_timeout_s: 60}
  - {name: px4-1, transport: tcp, address: "127.0.0.1:4561", autopilot: px4, connect_timeout_s: 60}

assessment:
  indicators:
    - {quantity: vel, axis: 1, weight: 1.0, target: 0.0}   # the reference's East velocity
  eta: 5
  fall: {rule: strict}

gates:
  mission_completed: true     # every control sequence flown as written (a fall ends it early)
