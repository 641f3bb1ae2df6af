# Seed 002's slip-recovery experiment on the PyBullet robot, a handful of runs: the same
# 3 m drive under three rope pulls as campaigns/slip-recovery.yaml, on physics instead of
# the surrogate, so the bound checks are shown on physics too. The scenario is
# slip-rope-noisy (2 % odometry and power noise, seeded per run) so that each run is a
# different world: on slip-rope the physics is deterministic and every run repeats the
# first. The cost noise (additive, sigma 2,000 J/m) is on the scale of R*'s delta
# (5,000 J/m) so that it can change a decision; 5 % multiplicative noise on a 29.6 J/m
# drive cost (1.5 J/m) could not. Chunks of one run: `--workers 2` keeps both cores busy.
campaign: pybullet-slip-rope
description: >-
  A 3 m DRIVE on slip-rope-noisy (three 350 N pulls of 3 s from 0.9, 1.1 and 1.3 m; 2 %
  odometry and power noise) on the PyBullet robot. R* (alpha 0.1, delta 5,000 J/m,
  lambda 750, rho 0.05: the dictionary's defaults) against the graph's lower bounds
  (calibrated on this robot); cost feedback as measured, or with additive noise of sigma
  2,000 J/m (0.4 delta: a drive step's cost occasionally reads above delta). The pull must
  make R* leave driving and come back within 2.5 m, and every run must complete the 3 m.
scenario: slip-rope-noisy
plant: pybullet
reference:
  - {mode: DRIVE, distance_m: 3.0}
policies:
  - {label: rstar, policy: {name: rstar, alpha: 0.1, delta: 5000.0, lam: 750.0, rho: 0.05}}
noise_levels:
  - name: none
  - name: additive-2000
    components: [{kind: additive, magnitude: 2000.0}]
runs: 4
master_seed: 20190302
loop: {chunk_runs: 1, trace_runs: 4}
bounds:
  - name: slip-triggers-a-switch
    kind: leaves
    policies: [rstar]
  - name: completes
    kind: completes
    policies: [rstar]
  - name: returns-within-2.5m
    kind: return
    policies: [rstar]
    max_m: 2.5
