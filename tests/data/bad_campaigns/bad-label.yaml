# expect: campaign-schema
# message: policies[0].label: 'my label' must be letters, digits, '_', '.', '+' and '-', starting with a letter or a digit
# at: label: my label
campaign: bad
scenario: flat
reference:
  - {mode: DRIVE, distance_m: 0.7}
policies:
  - label: my label
    policy: {name: mab, epsilon: 0.0}
noise_levels:
  - name: none
runs: 10
master_seed: 1
