# expect: 8:69: case `S1` (SIL, built-in autopilot): parameter `MPC_TILTMAX_AIR`: value 95 out of range: expected 1 to 89 deg
name: A built-in autopilot parameter out of its range
id: builtin-params-range
frames: [rflysim-quadx-default]
sequences:
  hover: [arm, {takeoff: {alt_m: 2}}]
cases:
  - {id: S1, frame: rflysim-quadx-default, sequence: hover, params: {MPC_TILTMAX_AIR: 95}}
