# expect: campaign-schema
# message: runs: must be at least 1 (got -5)
# at: runs: -5
campaign: bad
scenario: flat
reference:
  - {mode: DRIVE, distance_m: 0.7}
policies:
  - label: mab
    policy: {name: mab, epsilon: 0.0}
noise_levels:
  - name: none
runs: -5
master_seed: 1
