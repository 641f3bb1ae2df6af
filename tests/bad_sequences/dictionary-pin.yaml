# expect: dictionary-pin
sequence: bad-pin
sol: 9
dictionary: {name: robosimian, version: 7}
commands:
  - cmd: TRAVERSE
    args: {distance_m: 1.0, mode: DRIVE}
