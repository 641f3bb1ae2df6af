# Every kind of cost-feedback noise (rstar_exec/sim/noise.py) on fig8-noise's traverse:
# dropout (no measurement: the policy is not updated and keeps its action), a bias drifting
# up or down with distance, and all five kinds at once.
campaign: noise-kinds
description: >-
  fig8-noise's traverse (drive 0.7 m / inch-worm 0.5 m, five times) and policies under
  dropout, drift (+-300 J/m per metre travelled; the graph's costs are PyBullet's, 29.6 J/m
  driving, 2,640 J/m inch-worming) and all five noise kinds together. R* stays
  inside the envelope under every kind. A dropout keeps the bandit in the mode it is
  trying until a measurement arrives, so its round of sculling and walking lasts longer
  and its worst case leaves the envelope with no noise on the values at all; a drift
  shifts every mode alike and leaves the bandit unmoved.
scenario: flat
reference:
  - {mode: DRIVE, distance_m: 0.7}
  - {mode: INCHWORM, distance_m: 0.5}
  - {mode: DRIVE, distance_m: 0.7}
  - {mode: INCHWORM, distance_m: 0.5}
  - {mode: DRIVE, distance_m: 0.7}
  - {mode: INCHWORM, distance_m: 0.5}
  - {mode: DRIVE, distance_m: 0.7}
  - {mode: INCHWORM, distance_m: 0.5}
  - {mode: DRIVE, distance_m: 0.7}
  - {mode: INCHWORM, distance_m: 0.5}
policies:
  - label: rstar
    policy: {name: rstar, alpha: 0.1, delta: 5000.0, lam: 750.0, rho: 0.05}
  - label: mab
    policy: {name: mab, epsilon: 0.0}
noise_levels:
  - name: none
  - name: dropout-0.5
    components: [{kind: dropout, magnitude: 0.5}]
  - name: drift+300
    components: [{kind: drift, magnitude: 300.0}]
  - name: drift-300
    components: [{kind: drift, magnitude: -300.0}]
  - name: all-five
    components:
      - {kind: additive, magnitude: 750.0}
      - {kind: multiplicative, magnitude: 0.3}
      - {kind: outliers, magnitude: 2000.0, rate: 0.05}
      - {kind: dropout, magnitude: 0.2}
      - {kind: drift, magnitude: 100.0}
runs: 2000
master_seed: 20190302
loop: {chunk_runs: 500, trace_runs: 20, max_steps_per_leg: 200}
bounds:
  - name: rstar-inside-envelope
    kind: envelope
    policies: [rstar]
    energy: mobility
    margin_j: 150.0
  - name: mab-inside-envelope-under-drift
    kind: envelope
    policies: [mab]
    noise_levels: [none, drift+300, drift-300]
    energy: mobility
    margin_j: 150.0
  - name: mab-leaves-envelope-under-dropout
    kind: envelope
    policies: [mab]
    noise_levels: [dropout-0.5, all-five]
    energy: mobility
    margin_j: 150.0
    expect: fail
