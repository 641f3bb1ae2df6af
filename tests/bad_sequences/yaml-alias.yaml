# expect: yaml-alias
sequence: bad-16
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - &t {cmd: TRAVERSE, args: {distance_m: 1.0, mode: DRIVE}}
  - *t
