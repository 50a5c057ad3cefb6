# expect: 9:69: case `S1` (with defaults.params): parameters `MC_DTERM_CUTOFF` and `IMU_DGYRO_CUTOFF` set the same D-term low-pass: give one
name: The D-term cutoff under both of its names
id: builtin-params-dterm
frames: [rflysim-quadx-default]
sequences:
  hover: [arm, {takeoff: {alt_m: 2}}]
defaults: {params: {MC_DTERM_CUTOFF: 0}}
cases:
  - {id: S1, frame: rflysim-quadx-default, sequence: hover, params: {IMU_DGYRO_CUTOFF: 20}}
