# expect: yaml-multi-document
sequence: bad-22
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - cmd: TRAVERSE
    args: {distance_m: 1.0, mode: DRIVE}
---
sequence: second
