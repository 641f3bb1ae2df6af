# expect: yaml-key-type
sequence: bad-20
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - cmd: TRAVERSE
    args: {1: 1.0, mode: DRIVE}
