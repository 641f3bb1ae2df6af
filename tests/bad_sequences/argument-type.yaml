# expect: argument-type
sequence: bad-0
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - cmd: TRAVERSE
    args: {distance_m: true, mode: DRIVE}
