# expect: mode-unreachable
# graph: graphs/parked.yaml
sequence: bad-mode-unreachable
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - cmd: TRAVERSE
    args: {distance_m: 1.0, mode: DRIVE}
  - cmd: TRAVERSE
    args: {distance_m: 1.0, mode: WALK}
