# expect: 9:1: duplicate key `gates`: each key may appear only once
name: b
id: b
sequences:
  s: [arm, {wait: {s: 5}}]
cases:
  - {id: C1, frame: feisi-fs-x200, sequence: s}
gates: {no_fall: true}
gates: {no_fall: true}
