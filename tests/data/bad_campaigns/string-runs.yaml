# expect: campaign-schema
# message: runs: must be a whole number, not 'ten' (str)
# at: runs: ten
campaign: bad
scenario: flat
reference:
  - {mode: DRIVE, distance_m: 0.7}
policies:
  - label: mab
    policy: {name: mab, epsilon: 0.0}
noise_levels:
  - name: none
runs: ten
master_seed: 1
