# Seed 002, section 5, Fig. 8: "Under no noise, the MAB approach has the optimal performance
# [...] The R* approach is sub-optimal as the robot was given reference sequence to drive
# for 0.7m and inchworm for 0.5m. [...] under noise in the reward signal the worst case
# behavior for MAB is unbounded unlike the R* approach which is bounded between driving and
# inch-worming performance levels."
campaign: fig8-noise
description: >-
  Seed 002 Fig. 8 on the surrogate, flat firm ground. The reference (drive 0.7 m, then
  inch-worm 0.5 m) is commanded five times over, 6 m in all, so that the bandit's one
  round of exploring every mode is paid back by driving. MAB is greedy after trying each
  mode once (epsilon 0: without noise it maximises energy efficiency, i.e. it drives).
  Noise is injected into the cost feedback only. The envelope is checked on the energy of
  the mobility primitives (the cost levels of Fig. 8: the graph's C-bar, 29.6 J/m driving,
  2,640 J/m inch-worming, as measured on the PyBullet robot), with a 150 J margin: one round
  of the bandit's exploration (a 230 J scull step and a 923 J walk step) ends 100 J above the
  inch-worm line; noise magnitudes are on the same scale (R*: the dictionary's defaults,
  delta 5,000 J/m, lambda 750). Posture-transition energy is in the total-energy figures
  and the final-energy table.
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
  - name: additive-3000
    components: [{kind: additive, magnitude: 3000.0}]
  - name: multiplicative-0.5
    components: [{kind: multiplicative, magnitude: 0.5}]
  - name: outliers-2000
    components: [{kind: outliers, magnitude: 2000.0, rate: 0.1}]
runs: 10000
master_seed: 20190302
loop: {chunk_runs: 1250, trace_runs: 30, max_steps_per_leg: 200}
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
    noise_levels: [additive-3000, multiplicative-0.5, outliers-2000]
    energy: mobility
    margin_j: 150.0
    expect: fail
