# expect: 8:11: defaults.params (SIL cases, built-in autopilot): parameter `MC_ROLLRATE_FF` is not a parameter of the built-in autopilot: expected one of MC_ROLLRATE_P,
name: An autopilot parameter the built-in autopilot does not have
id: builtin-params-unknown
frames: [rflysim-quadx-default]
sequences:
  hover: [arm, {takeoff: {alt_m: 2}}]
defaults:
  params: {MC_ROLLRATE_P: 0.15, MC_ROLLRATE_FF: 0.1}
cases:
  - {id: S1, frame: rflysim-quadx-default, sequence: hover}
  - {id: S2, frame: rflysim-quadx-default, sequence: hover}
