# expect: 10:80: case `H1`: parameter `MPC-XY-VEL` is not a PX4 parameter name: expected 1 to 16 characters from A-Z, 0-9 and _ (e.g. SYS_FAILURE_EN)
name: A PX4 parameter name PX4 cannot have
id: px4-params-bad-name
frames: [rflysim-quadx-default]
sequences:
  hover:
    - arm
    - takeoff: {alt_m: 2}
cases:
  - {id: H1, frame: rflysim-quadx-default, sequence: hover, mode: hil, params: {MPC-XY-VEL: 8}}
rigs:
  - {name: sitl-0, transport: tcp, address: "127.0.0.1:4560", autopilot: px4}
