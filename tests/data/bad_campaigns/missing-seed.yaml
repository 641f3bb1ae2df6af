# expect: campaign-schema
# message: required field 'master_seed' is missing
# at: campaign: bad
campaign: bad
scenario: flat
reference:
  - {mode: DRIVE, distance_m: 0.7}
policies:
  - label: mab
    policy: {name: mab, epsilon: 0.0}
noise_levels:
  - name: none
runs: 10

