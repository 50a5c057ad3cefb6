# The public RFlySimSafe failure data set (Quad/QuadFailureDataSet{HITL,SITL}): 29 fault
# scenarios ST001-ST029, each with its control sequence exactly as the data set's readme gives it
# (legacy RflySim grammar, shared/data/rflysimsafe/README.md section 4). The data set was flown
# with the RflySim classic F450 motor set at m = 1.515 kg. Fault names are the readme's; where the
# readme and the 2022 model code disagree (123542, 123456, 123458), the default catalog follows the
# readme (see fault-catalog/rflysim-default.yaml).
name: RFlySimSafe public failure data set (29 cases)
id: rflysimsafe-dataset
description: >
  Arm, wait 5 s, take off to 15 m, wait 15 s, (ST011-ST015: fly towards x = 250 m), inject the
  fault, then wait 10 s (ST001-ST010) or 15 s (ST011-ST029). Assessed as the reference does:
  East velocity, strict fall rule.

requirements:
  - {id: DS-1, text: "Reproduce the outcome (fall / no fall) of every data-set case in SIL."}

# Each case is also compared with its real HITL flight (TrueData of the public data set, read
# from the shared data next to the repository): fall / no-fall agreement and Eq. 7 on the
# pre-fault tracking error. Without the data the cases still fly; their entries say
# "real log not found".
credibility:
  real_log: "../../shared/data/rflysimsafe/HITL/{id}"
  metric: mean
  threshold_percent: 50

defaults:
  mode: sil
  catalog: rflysim-default
  seed: 1
  max_time_s: 60
  # The HITL rig's sensor rate: in the HITL ULogs the Pixhawk received one HIL sensor sample
  # every 15.2 ms (65.7 Hz, median over the 10 s after the injection; 27 of the 29 flights
  # ran at this rate then, docs/sensor-faults.md) and PX4 ran its rate and attitude loops on
  # each sample. Each sample carries one noise draw, so the loops see the noise faults as the
  # rig's autopilot did.
  rates: {physics_hz: 1000, rate_loop_hz: 65.7, attitude_loop_hz: 65.7, position_loop_hz: 50, trace_hz: 100}
  # The autopilot's parameters as the data set's firmware flew them, read from the parameter
  # section of its ULogs (pyulog `initial_parameters`; docs/sensor-faults.md): identical in all
  # 29 HITL logs (PX4 1.10.0 on the Pixhawk), and the same rate and attitude gains and tilt limit
  # in the five SITL logs (PX4 1.12). Facts of the rigs, not tuning: the built-in autopilot's
  # own gains (roll rate P 0.070 in PX4's units) are neither these nor PX4 1.15's. IMU_DGYRO_CUTOFF
  # 0 is the HITL firmware's MC_DTERM_CUTOFF 0 (no D-term filter; SITL 30 Hz) under PX4 1.15's
  # name for the same filter, which PX4 1.15 rigs also know (`--twin --px4`); IMU_GYRO_CUTOFF is not in the HITL
  # logs and at 65.7 Hz the built-in's 40 Hz gyro filter is off anyway. EKF2_ACC_NOISE (0.35 in
  # both) is left out: measured, the built-in estimator's fixed accelerometer weight does not
  # reproduce the HITL response (docs/sensor-faults.md).
  # EKF2_GPS_CHECK 0 is not the firmware's value (245, as PX4 1.15's) but what its receiver
  # checks did in flight: before PX4 commit a653073d4f (December 2023) EKF2 used them only to
  # start GPS fusion and went on fusing every 3D fix in flight (the HITL ULogs of ST014/ST015:
  # the satellite check fails from 23.9 s, xy_valid stays true to the landing). PX4 1.15 and the
  # built-in apply the checks to each fix; with none selected both take every 3D fix, as the
  # data set's firmware did (docs/twin.md, "GPS receiver checks and the position-loss failsafe").
  # The horizontal velocity gains are the firmware's MPC_XY_VEL_P / _I / _D (0.09, 0.02, 0.01,
  # PX4 1.10's normalised thrust per m/s, per m and per m/s²) in PX4 1.15's acceleration units
  # on this vehicle: PX4 1.10 tilts by thrust_NE / thrust_D, and the HITL vehicle hovered at
  # thrust 0.627 (median of the 29 HITL ULogs' actuator_controls_0 over the 5 s before the
  # injection), so one unit is 9.80665 / 0.627 = 15.6 m/s² (docs/sensor-faults.md, "The
  # velocity controller's D term"). MPC_XY_P and MPC_VELD_LP are the firmware's and the
  # built-in's alike; the vertical gains are not converted (that needs the motor law's slope)
  # and stay the built-in's.
  params: {MC_ROLLRATE_P: 0.15, MC_ROLLRATE_I: 0.2, MC_ROLLRATE_D: 0.003,
           MC_PITCHRATE_P: 0.15, MC_PITCHRATE_I: 0.2, MC_PITCHRATE_D: 0.003,
           MC_YAWRATE_P: 0.2, MC_YAWRATE_I: 0.1, MC_YAWRATE_D: 0,
           IMU_DGYRO_CUTOFF: 0, MC_ROLL_P: 6.5, MC_PITCH_P: 6.5, MC_YAW_P: 2.8,
           MPC_TILTMAX_AIR: 45, EKF2_GPS_CHECK: 0,
           MPC_XY_P: 0.95, MPC_XY_VEL_P_ACC: 1.41, MPC_XY_VEL_I_ACC: 0.31, MPC_XY_VEL_D_ACC: 0.156,
           MPC_VELD_LP: 5}

frames: [rflysim-classic-f450]

sequences:
  st001: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123450,1,0.8;1,1,10"   # Power: Motor Fault (123450)
  st002: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123450,1,0.6;1,1,10"   # Power: Motor Fault (123450)
  st003: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123450,1,0.4;1,1,10"   # Power: Motor Fault (123450)
  st004: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123450,1,0.2;1,1,10"   # Power: Motor Fault (123450)
  st005: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123450,1,0;1,1,10"   # Power: Motor Fault (123450)
  st006: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123453;1,1,10"   # Battery: Battery Fault (123453)
  st007: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123454,0.5;1,1,10"   # Battery: Low Voltage (123454)
  st008: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123454,0;1,1,10"   # Battery: Low Voltage (123454)
  st009: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123455,0.5;1,1,10"   # Battery: Low Power (123455)
  st010: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123455,0;1,1,10"   # Battery: Low Power (123455)
  st011: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,3,250,0,-15;2,6,123548,123548,20,3,10;1,1,15"   # GPS: Noise Interference (123548)
  st012: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,3,250,0,-15;2,6,123548,123548,50,3,10;1,1,15"   # GPS: Noise Interference (123548)
  st013: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,3,250,0,-15;2,6,123548,123548,150,3,10;1,1,15"   # GPS: Noise Interference (123548)
  st014: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,3,250,0,-15;2,6,123548,123548,0,3,5;1,1,15"   # GPS: Search Star Fault (123548)
  st015: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,3,250,0,-15;2,6,123548,123548,0,3,0;1,1,15"   # GPS: Search Star Fault (123548)
  st016: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123456,1.5;1,1,15"   # Load: Load Leak (123456)
  st017: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123458,0.7,0.5;1,1,15"   # Load: Load Drift (123458)
  st018: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123458,1,0.5;1,1,15"   # Load: Load Drift (123458)
  st019: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123459,123459,3,4,5;1,1,15"   # Wind: Const Wind (123459)
  st020: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123540,15,30;1,1,15"   # Wind: Gust Wind (123540)
  st021: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123542,5;1,1,15"   # Wind: Turbulent Wind (123542)
  st022: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123544,5;1,1,15"   # Sensor: Accelerometer Noise Gain (123544)
  st023: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123544,15;1,1,15"   # Sensor: Accelerometer Noise Gain (123544)
  st024: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123544,30;1,1,15"   # Sensor: Accelerometer Noise Gain (123544)
  st025: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123545,5;1,1,15"   # Sensor: Gyroscope Noise Gain (123545)
  st026: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123545,15;1,1,15"   # Sensor: Gyroscope Noise Gain (123545)
  st027: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123545,30;1,1,15"   # Sensor: Gyroscope Noise Gain (123545)
  st028: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123546,10;1,1,15"   # Sensor: Magnetometer Noise Gain (123546)
  st029: "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123546,30;1,1,15"   # Sensor: Magnetometer Noise Gain (123546)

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

assessment:
  indicators:
    - {quantity: vel, axis: 1, weight: 1.0, target: 0.0}   # the reference's East velocity
  eta: 5
  fall: {rule: strict}

gates:
  mission_completed: true     # every control sequence flown as written (a fall ends it early)
