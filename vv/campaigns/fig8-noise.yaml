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
  the mobility primitives (the cost levels of Fig. 8: 12 J/m driving, 45 J/m inch-worming);
  posture-transition energy is in the total-energy figures and the final-energy table.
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
    policy: {name: rstar, alpha: 0.1, delta: 3.0, lam: 5.0, rho: 0.05}
  - label: mab
    policy: {name: mab, epsilon: 0.0}
noise_levels:
  - name: none
  - name: additive-30
    components: [{kind: additive, magnitude: 30.0}]
  - name: multiplicative-0.5
    components: [{kind: multiplicative, magnitude: 0.5}]
  - name: outliers-30
    components: [{kind: outliers, magnitude: 30.0, rate: 0.1}]
runs: 10000
master_seed: 20190302
loop: {chunk_runs: 1250, trace_runs: 30, max_steps_per_leg: 200}
bounds:
  - name: rstar-inside-envelope
    kind: envelope
    policies: [rstar]
    energy: mobility
    margin_j: 15.0
  - name: rstar-completes
    kind: completes
    policies: [rstar]
  - name: mab-inside-envelope-without-noise
    kind: envelope
    policies: [mab]
    noise_levels: [none]
    energy: mobility
    margin_j: 15.0
  - name: mab-leaves-envelope-under-noise
    kind: envelope
    policies: [mab]
    noise_levels: [additive-30, multiplicative-0.5, outliers-30]
    energy: mobility
    margin_j: 15.0
    expect: fail
