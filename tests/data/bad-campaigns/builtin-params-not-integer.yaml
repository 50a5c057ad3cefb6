# expect: 8:69: case `S1` (SIL, built-in autopilot): parameter `EKF2_GPS_CHECK`: value 245.5 is not an integer: expected a whole number from 0 to 511
name: A built-in autopilot bitmask parameter that is not a whole number
id: builtin-params-integer
frames: [rflysim-quadx-default]
sequences:
  hover: [arm, {takeoff: {alt_m: 2}}]
cases:
  - {id: S1, frame: rflysim-quadx-default, sequence: hover, params: {EKF2_GPS_CHECK: 245.5}}
