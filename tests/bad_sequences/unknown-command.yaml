# expect: unknown-command
sequence: bad-14
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - cmd: TRAVRSE
    args: {distance_m: 1.0, mode: DRIVE}
