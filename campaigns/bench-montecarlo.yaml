# Monte Carlo benchmark (issue #9): one case family flown with 10,000 seeds — the RflySim
# default quad hovering at 5 m loses 57.7 % of motor 1 (efficiency 0.423, near the closed-loop
# no-fall margin, so the seed's sensor noise decides between spinning survival and a fall).
# Used by `benches/montecarlo-10k.sh`; it measures throughput and gives a crash rate with a
# narrow Wilson interval. Not a safety study (a search for the margin is campaigns/safety-margin.yaml).
name: Monte Carlo benchmark, 10000 seeds
id: bench-montecarlo
description: >
  Hover at 5 m, motor 1 drops to 42.3 % efficiency, 10 s more; 10,000 seeds of one case.

defaults:
  mode: sil
  max_time_s: 25

frames: [rflysim-quadx-default]

faults:
  motor1_weak: {kind: motor_efficiency, with: {efficiency: [0.423, 1.0, 1.0, 1.0]}}

sequences:
  hover_inject:
    - arm
    - takeoff: {alt_m: 5}
    - wait: {s: 5}
    - inject: {fault: motor1_weak}
    - wait: {s: 10}

matrix:
  frames: [rflysim-quadx-default]
  faults: [motor1_weak]
  sequences: [hover_inject]
  seeds: {count: 10000, start: 1}

monte_carlo: {min_seeds: 2, histogram_bins: 10}
