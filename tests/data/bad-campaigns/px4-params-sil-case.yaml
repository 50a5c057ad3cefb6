# expect: 10:69: case `S1` (SIL, built-in autopilot): parameter `SYS_FAILURE_EN` is not a parameter of the built-in autopilot: expected one of MC_ROLLRATE_P, MC_ROLLRATE_I,
name: PX4 parameters on a SIL case
id: px4-params-sil
frames: [rflysim-quadx-default]
sequences:
  hover:
    - arm
    - takeoff: {alt_m: 2}
cases:
  - {id: S1, frame: rflysim-quadx-default, sequence: hover, params: {SYS_FAILURE_EN: 1}}
