# One short hover flown through a MAVLink HIL rig: PX4 SITL (or rflysat's emulated autopilot)
# connects to rflysat, which listens on 127.0.0.1:4560 as PX4's simulator does (jMAVSim,
# Gazebo, CopterSim). rflysat is the simulator side: sensors out, actuator outputs in, in
# lockstep; the mission (arm, take-off, hover, land) goes to the autopilot as MAVLink commands.
#
#   rflysat run campaigns/px4-sitl.yaml
#   # then, within connect_timeout_s, start the autopilot:
#   #   PX4:      make px4_sitl none_iris   (PX4_SIM_HOSTNAME=127.0.0.1; PX4 connects to 4560)
#   #   emulated: rflysat rig emulate --connect tcp:127.0.0.1:4560 --campaign campaigns/px4-sitl.yaml
#
# A rig failure (nobody connects, no heartbeat, the link drops or stalls) is a rig error
# (exit 3), never a pass or fail; the case is retried up to twice.
name: PX4 SITL hover through the HIL rig
id: px4-sitl
description: >
  Arm, take off to 2.5 m, hover 10 s and land, flown by an autopilot over MAVLink HIL
  (PX4 SITL over TCP, or `rflysat rig emulate`), with the vehicle simulated by rflysat.

defaults:
  mode: hil
  seed: 1
  max_time_s: 50

frames: [rflysim-quadx-default]

sequences:
  hover:
    - wait: {s: 8}             # PX4 refuses to arm until its estimator has converged
    - arm
    - takeoff: {alt_m: 2.5}
    - wait_until: {condition: {altitude_above: {alt_m: 2.2}}, timeout_s: 15}
    - wait: {s: 10}
    - land
    - wait: {s: 2}

cases:
  - {id: SITL-HOVER, frame: rflysim-quadx-default, faults: [], sequence: hover}

rigs:
  # PX4 SITL instance 0 connects to 4560 (instance i to 4560 + i). Give PX4 time to boot.
  - {name: sitl-0, transport: tcp, address: "127.0.0.1:4560", autopilot: px4, connect_timeout_s: 60}

gates:
  no_fall: true
  mission_completed: true
