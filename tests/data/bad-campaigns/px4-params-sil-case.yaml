# expect: 10:69: case `S1`: `params` are autopilot (PX4) parameters and need `mode: hil` on a PX4 rig
name: PX4 parameters on a SIL case
id: px4-params-sil
frames: [rflysim-quadx-default]
sequences:
  hover:
    - arm
    - takeoff: {alt_m: 2}
cases:
  - {id: S1, frame: rflysim-quadx-default, sequence: hover, params: {SYS_FAILURE_EN: 1}}
