# expect: 7:55: expected a whole number, zero or more
name: b
id: b
sequences:
  s: [arm, {wait: {s: 5}}]
cases:
  - {id: C1, frame: feisi-fs-x200, sequence: s, seed: -1}
