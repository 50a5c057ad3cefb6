# expect: 7:2: a tab in the indentation: use spaces
name: b
id: b
sequences:
  s: [arm, {wait: {s: 5}}]
cases:
	- {id: C1, frame: feisi-fs-x200, sequence: s}
