# expect: yaml-ambiguous
sequence: bad-17
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - cmd: SET_ARTICULATION
    args: {enabled: yes}
