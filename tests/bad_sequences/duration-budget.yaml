# expect: duration-budget
sequence: bad-4
sol: 9
dictionary: {name: robosimian, version: 1}
budgets: {duration_s: 60.0}
commands:
  - cmd: TRAVERSE
    args: {distance_m: 3.0, mode: DRIVE}
