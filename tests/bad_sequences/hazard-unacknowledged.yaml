# expect: hazard-unacknowledged
sequence: bad-7
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - cmd: RSTAR_RESET_BOUNDS
  - cmd: TRAVERSE
    args: {distance_m: 1.0, mode: DRIVE}
