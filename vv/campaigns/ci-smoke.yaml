# fig8-noise in miniature, for the tests: 200 runs, two noise levels.
campaign: ci-smoke
description: >-
  Seed 002 Fig. 8 on the surrogate, flat firm ground. The reference (drive 0.7 m, then
  inch-worm 0.5 m) is commanded five times over, 6 m in all, so that the bandit's one
  round of exploring every mode is paid back by driving. MAB is greedy after trying each
  mode once (epsilon 0: without noise it maximises energy efficiency, i.e. it drives).
  Noise is injected into the cost feedback only. The envelope is checked on the energy of
  the mobility primitives (the graph's PyBullet C-bar: 29.6 J/m driving, 2,640 inch-worming;
  margin 150 J, see fig8-noise); transition energy is in the total-energy figures.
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
  - name: additive-1500-mult-1.5
    components: [{kind: additive, magnitude: 1500.0}, {kind: multiplicative, magnitude: 1.5}]
runs: 200
master_seed: 20190302
loop: {chunk_runs: 50, trace_runs: 10}
bounds:
  - name: rstar-inside-envelope
    kind: envelope
    policies: [rstar]
    energy: mobility
    margin_j: 150.0
  - name: rstar-completes
    kind: completes
    policies: [rstar]
  - name: mab-inside-envelope-without-noise
    kind: envelope
    policies: [mab]
    noise_levels: [none]
    energy: mobility
    margin_j: 150.0
  - name: mab-leaves-envelope-under-noise
    kind: envelope
    policies: [mab]
    noise_levels: [additive-1500-mult-1.5]
    energy: mobility
    margin_j: 150.0
    expect: fail
