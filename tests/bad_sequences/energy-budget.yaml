# expect: energy-budget
sequence: bad-5
sol: 9
dictionary: {name: robosimian, version: 1}
budgets: {energy_j: 50.0}
commands:
  - cmd: TRAVERSE
    args: {distance_m: 3.0, mode: DRIVE}
