# expect: command-shape
sequence: bad-2
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - TRAVERSE 1.0 DRIVE
