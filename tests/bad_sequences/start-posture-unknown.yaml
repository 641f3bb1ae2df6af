# expect: start-posture-unknown
sequence: bad-12
sol: 9
dictionary: {name: robosimian, version: 1}
start_posture: UPSIDE_DOWN
commands:
  - cmd: TRAVERSE
    args: {distance_m: 1.0, mode: DRIVE}
