# expect: 13:5: rig `sitl-252`: port 4812 would be PX4 SITL instance 252, and PX4 SITL runs as instances 0 … 249 only
name: A PX4 SITL rig on an instance PX4's port scheme cannot give it
id: px4-instance-past-the-port-scheme
frames: [rflysim-quadx-default]
sequences:
  hover:
    - arm
    - takeoff: {alt_m: 2}
cases:
  - {id: H1, frame: rflysim-quadx-default, sequence: hover, mode: hil}
rigs:
  - {name: sitl-249, transport: tcp, address: "127.0.0.1:4809", autopilot: px4}
  - {name: sitl-252, transport: tcp, address: "127.0.0.1:4812", autopilot: px4}
