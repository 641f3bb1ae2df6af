# expect: yaml-too-deep
sequence: bad-28
sol: 9
dictionary: {name: robosimian, version: 1}
commands:
  - [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]
