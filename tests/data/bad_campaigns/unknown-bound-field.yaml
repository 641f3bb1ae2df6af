# expect: campaign-schema
# message: unknown field 'margin' in bounds[0]; did you mean 'margin_j'?
# at: margin: 150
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
master_seed: 1
bounds:
  - {name: b, kind: envelope, policies: [mab], margin: 150.0}
