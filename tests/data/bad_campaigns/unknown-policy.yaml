# expect: campaign-schema
# message: policies[0].policy.name: 'mub' is not one of
# at: name: mub
campaign: bad
scenario: flat
reference:
  - {mode: DRIVE, distance_m: 0.7}
policies:
  - label: mab
    policy: {name: mub, epsilon: 0.0}
noise_levels:
  - name: none
runs: 10
master_seed: 1
