# expect: yaml-merge-key
sequence: bad-21
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - {<<: {cmd: STOP}}
