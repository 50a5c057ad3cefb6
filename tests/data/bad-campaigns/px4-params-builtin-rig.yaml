# expect: 12:5: rig `emu`: `params` are PX4 parameters and need `autopilot: px4`
name: PX4 parameters on an emulated (built-in) rig
id: px4-params-builtin-rig
frames: [rflysim-quadx-default]
sequences:
  hover:
    - arm
    - takeoff: {alt_m: 2}
cases:
  - {id: H1, frame: rflysim-quadx-default, sequence: hover, mode: hil}
rigs:
  - {name: emu, transport: tcp, address: "127.0.0.1:4560", autopilot: builtin, params: {SYS_FAILURE_EN: 1}}
