# One short hover flown by real PX4 SITL: rflysat starts PX4 (instance 0, airframe none_iris),
# listens on 127.0.0.1:4560 as PX4's simulator does (jMAVSim, Gazebo, CopterSim) and is the
# simulator side: sensors out at 250 Hz, actuator outputs in, in lockstep. The mission (arm,
# take-off, hover, land) goes to PX4 as MAVLink commands on its ground-station port (UDP 18570).
#
#   rflysat run campaigns/px4-sitl.yaml --px4 ../shared/px4-sitl
#   # or: RFLYSAT_PX4=PX4-Autopilot/build/px4_sitl_default rflysat run campaigns/px4-sitl.yaml
#
# PX4's console and ULog are kept in OUT/artifacts/SITL-HOVER/. To fly an autopilot you start
# yourself instead, set `external: true` on the rig, run the campaign, then start it, e.g.
#   rflysat rig emulate --connect tcp:127.0.0.1:4560 --campaign campaigns/px4-sitl.yaml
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
  # PX4 SITL instance 0 connects to 4560 (instance i to 4560 + i) and takes commands on UDP
  # 18570 + i. Give PX4 time to boot.
  - {name: sitl-0, transport: tcp, address: "127.0.0.1:4560", autopilot: px4, connect_timeout_s: 60}

gates:
  no_fall: true
  mission_completed: true
