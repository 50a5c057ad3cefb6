# expect: 11:7: a second bare `inject` (the first is on line 9): a bare `inject` injects all of the case's own faults at once, so this one would inject them twice
name: bad
id: bad
frames: [feisi-fs-x200]
faults:
  noise: {id: 1E298, params: [5]}
sequences:
  s:
    - inject
    - wait: {s: 5}
    - inject
matrix:
  faults: [noise]
  sequences: [s]
