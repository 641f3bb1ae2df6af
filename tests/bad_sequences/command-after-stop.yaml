# expect: command-after-stop
sequence: bad-1
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - cmd: STOP
  - cmd: TRAVERSE
    args: {distance_m: 1.0, mode: DRIVE}
