# expect: unknown-argument
sequence: bad-13
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - cmd: TRAVERSE
    args: {distance_m: 1.0, mode: DRIVE, speed: 2.0}
