# expect: yaml-duplicate-key
sequence: bad-18
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - cmd: TRAVERSE
    args: {distance_m: 1.0, distance_m: 2.0, mode: DRIVE}
