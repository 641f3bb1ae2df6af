# expect: posture-unreachable
# graph: graphs/parked.yaml
sequence: bad-posture-unreachable
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - cmd: TRAVERSE
    args: {distance_m: 1.0, mode: DRIVE}
  - cmd: GOTO_POSTURE
    args: {posture: WALK_STANCE}
