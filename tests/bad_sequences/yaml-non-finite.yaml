# expect: yaml-non-finite
sequence: bad-23
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - cmd: TRAVERSE
    args: {distance_m: .nan, mode: DRIVE}
