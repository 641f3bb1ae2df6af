# expect: campaign-schema
# message: unknown noise kind 'additiv' in noise_levels[1].components[0]; expected one of additive, multiplicative, outliers, dropout, drift; did you mean 'additive'?
# at: kind: additiv
campaign: bad
scenario: flat
reference:
  - {mode: DRIVE, distance_m: 0.7}
policies:
  - label: mab
    policy: {name: mab, epsilon: 0.0}
noise_levels:
  - name: none
  - name: n1
    components: [{kind: additiv, magnitude: 1.0}]
runs: 10
master_seed: 1
