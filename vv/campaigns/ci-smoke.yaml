# A campaign small enough for the tests: Fig. 8's claim on a handful of runs.
campaign: ci-smoke
description: Seed 002 Fig. 8 in miniature (tests and CI).
scenario: flat
reference:
  - {mode: DRIVE, distance_m: 0.7}
  - {mode: INCHWORM, distance_m: 0.5}
policies:
  - label: rstar
    policy: {name: rstar, alpha: 0.1, delta: 3.0, lam: 5.0, rho: 0.05}
  - label: mab
    policy: {name: mab, epsilon: 0.1}
noise_levels:
  - name: none
  - name: additive-20
    components: [{kind: additive, magnitude: 20.0}]
runs: 64
master_seed: 20190302
loop: {chunk_runs: 16, trace_runs: 8}
bounds:
  - name: rstar-envelope
    kind: envelope
    policies: [rstar]
    margin_rel: 0.0
    margin_j: 30.0
  - name: mab-unbounded-under-noise
    kind: envelope
    policies: [mab]
    noise_levels: [additive-20]
    margin_rel: 0.0
    margin_j: 30.0
    expect: fail
