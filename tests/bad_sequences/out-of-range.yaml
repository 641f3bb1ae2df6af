# expect: out-of-range
sequence: bad-11
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - cmd: TRAVERSE
    args: {distance_m: 250.0, mode: DRIVE}
