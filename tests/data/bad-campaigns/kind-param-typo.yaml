# expect: 5:40: fault `weak`: unknown parameter `efficency` for kind `motor_efficiency` (did you mean `efficiency`?)
name: bad
id: bad
faults:
  weak: {kind: motor_efficiency, with: {efficency: [0.5]}}
sequences:
  s: [arm, {inject: {fault: weak}}, {wait: {s: 5}}]
cases:
  - {id: C1, frame: feisi-fs-x200, faults: [weak], sequence: s}
