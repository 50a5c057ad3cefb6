# expect: 5:40: fault `weak` (kind `motor_efficiency`): efficiency[0] (motor 1) = 1.5 is out of range: expected 0 to 1 (a fraction of nominal)
name: bad
id: bad
faults:
  weak: {kind: motor_efficiency, with: {efficiency: [1.5]}}
sequences:
  s: [arm, {inject: {fault: weak}}, {wait: {s: 5}}]
cases:
  - {id: C1, frame: feisi-fs-x200, faults: [weak], sequence: s}
