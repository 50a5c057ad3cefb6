# Safety margins of the RflySim default quad (rflysim-quadx-default) at hover, found by
# bisection in closed loop (every probe is a real SIL flight):
#  - the least motor-1 efficiency at which the vehicle still HOVERS (criterion `hover`: no fall,
#    station and heading held after settling). The static all-axis torque balance (vehicle-model
#    spec, "least motor efficiency that still hovers | 0.559") needs every rotor at hover thrust:
#    e >= u_hover / u_max = 0.5309 / 0.95 = 0.559 (derivation in src/search.rs).
#  - the least motor-1 efficiency at which it still avoids a FALL (criterion `no_fall`): a little
#    lower, because just below 0.559 the vehicle sinks slowly enough to land (the allocation, as
#    PX4's, keeps yaw and gives up collective). Both are reported; the gap between them is the
#    margin in which the vehicle can still land but not hover.
#  - the largest gyroscope noise gain (RflySim gain law) the vehicle survives without falling,
#    and the largest at which it still hovers. These differ by an order of magnitude: above a
#    gain of about 15 the noisy attitude corrupts the position estimate, the autopilot rejects
#    GPS as inconsistent, holds altitude without it and drifts tens of metres (no fall, but no
#    hover either).
name: Safety margins, RflySim default quad at hover
id: safety-margin
description: >
  Bisects the motor-1 efficiency to the value where the vehicle stops hovering and where it
  first falls (to 0.01), and the gyroscope noise gain to where it first falls (to 0.5), on
  rflysim-quadx-default.

defaults:
  mode: sil
  seed: 1
  max_time_s: 50

frames: [rflysim-quadx-default]

faults:
  motor1_weak:                 # the search sets efficiency[0] (motor 1); the others stay nominal
    kind: motor_efficiency
    with: {efficiency: [1.0, 1.0, 1.0, 1.0]}
  gyro_noisy:
    kind: gyro_noise
    with: {gain: 0}

sequences:
  hover_inject:
    - arm
    - takeoff: {alt_m: 5}
    - wait: {s: 8}               # settle at hover
    - inject: {fault: motor1_weak}
    - wait: {s: 30}              # a fall registers in seconds; a hover is judged after 20 s
  hover_inject_gyro:
    - arm
    - takeoff: {alt_m: 5}
    - wait: {s: 8}
    - inject: {fault: gyro_noisy}
    - wait: {s: 12}
  hover_inject_gyro_long:        # long enough for the hover criterion (settle_s 20)
    - arm
    - takeoff: {alt_m: 5}
    - wait: {s: 8}
    - inject: {fault: gyro_noisy}
    - wait: {s: 30}

search:
  - name: motor1_least_efficiency
    frame: rflysim-quadx-default
    fault: motor1_weak
    parameter: "efficiency[0]"
    range: [0.3, 1.0]            # falls at 0.3, hovers at 1.0
    criterion: hover
    hover:                       # the documented defaults (src/campaign/model.rs HoverLimits)
      settle_s: 20
      max_hold_error_m: 1.0
      max_yaw_rate_radps: 0.3
      max_heading_error_deg: 30
    tolerance: 0.01
    sequence: hover_inject
    seed: 1
  - name: motor1_least_efficiency_no_fall
    frame: rflysim-quadx-default
    fault: motor1_weak
    parameter: "efficiency[0]"
    range: [0.3, 1.0]
    criterion: no_fall
    tolerance: 0.01
    sequence: hover_inject
    seed: 1
  - name: gyro_noise_largest_gain
    frame: rflysim-quadx-default
    fault: gyro_noisy
    parameter: gain
    range: [0, 200]
    criterion: no_fall
    tolerance: 0.5
    sequence: hover_inject_gyro
    seed: 1
  - name: gyro_noise_largest_gain_hover
    frame: rflysim-quadx-default
    fault: gyro_noisy
    parameter: gain
    range: [0, 200]
    criterion: hover
    tolerance: 0.5
    sequence: hover_inject_gyro_long
    seed: 1
