# expect: field-invalid
sequence: bad-field
sol: -3
dictionary: {name: robosimian, version: 1}
commands:
  - cmd: TRAVERSE
    args: {distance_m: 1.0, mode: DRIVE}
