# expect: yaml-syntax
# message: not valid YAML: tab characters are not allowed for indentation in YAML; use spaces; no other check ran on this file
# at: 	- name: none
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
