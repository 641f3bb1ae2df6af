# expect: yaml-tag
sequence: bad-27
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - !!python/object/apply:os.system ["echo pwned"]
