# expect: precondition-unreachable
# graph: graphs/parked.yaml
sequence: bad-precondition-unreachable
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - cmd: TRAVERSE
    args: {distance_m: 1.0, mode: DRIVE}
  - cmd: IMU_CALIBRATE
    args: {duration_s: 30.0}
