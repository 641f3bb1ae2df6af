# expect: campaign-schema
# message: reference[0].mode: 'DRIV' is not one of DRIVE, INCHWORM, SCULL, WALK; did you mean 'DRIVE'?
# at: mode: DRIV
campaign: bad
scenario: flat
reference:
  - {mode: DRIV, distance_m: 0.7}
policies:
  - label: mab
    policy: {name: mab, epsilon: 0.0}
noise_levels:
  - name: none
runs: 10
master_seed: 1
