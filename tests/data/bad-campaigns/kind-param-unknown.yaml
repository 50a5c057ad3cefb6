# expect: 5:37: fault `calm`: unknown parameter `wind_n` for kind `wind_constant`: expected wind_ned_mps
name: bad
id: bad
faults:
  calm: {kind: wind_constant, with: {wind_n: 3}}
sequences:
  s: [arm, {inject: {fault: calm}}, {wait: {s: 5}}]
cases:
  - {id: C1, frame: feisi-fs-x200, faults: [calm], sequence: s}
