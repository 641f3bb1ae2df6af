# expect: unknown-field
sequence: bad-15
sol: 9
dictionary: {name: robosimian, version: 1}
comands_note: typo of a field
commands:
  - cmd: TRAVERSE
    args: {distance_m: 1.0, mode: DRIVE}
