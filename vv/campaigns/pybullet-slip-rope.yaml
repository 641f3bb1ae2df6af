# Seed 002's slip-recovery experiment on the PyBullet robot, a handful of runs: the same
# 3 m drive on slip-rope as campaigns/slip-recovery.yaml, on physics instead of the
# surrogate, with and without noise on the cost feedback, so the bound checks are shown
# on physics too. About 20-30 s of wall time per run on this machine (RTF ~10).
campaign: pybullet-slip-rope
description: >-
  A 3 m DRIVE on slip-rope (three 350 N pulls of 3 s from 0.9, 1.1 and 1.3 m) on the
  PyBullet robot. R* (alpha 0.1, delta 5,000 J/m, lambda 750, rho 0.05: the dictionary's
  defaults) against the graph's lower bounds (calibrated on this robot); cost feedback
  clean, or with 5 % multiplicative noise. The pull must make R* leave driving and come
  back within 2.5 m, and every run must complete the 3 m.
scenario: slip-rope
plant: pybullet
reference:
  - {mode: DRIVE, distance_m: 3.0}
policies:
  - {label: rstar, policy: {name: rstar, alpha: 0.1, delta: 5000.0, lam: 750.0, rho: 0.05}}
noise_levels:
  - name: none
  - name: multiplicative-5
    components: [{kind: multiplicative, magnitude: 0.05}]
runs: 2
master_seed: 20190302
loop: {chunk_runs: 2, trace_runs: 2}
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
