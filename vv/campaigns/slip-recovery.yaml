# Seed 002, section 5, "Slip Recovery Experiments" (Fig. 5-7): drive 3 m while a rope pulls
# the robot back three times in the middle; R* should switch to inch-worming (driving got
# dear) and return to driving "after a certain distance (~2m)". The sweep over alpha and
# lambda shows how that distance depends on them.
campaign: slip-recovery
description: >-
  A 3 m DRIVE on slip-rope (firm ground, three 350 N pulls of 3 s from 0.9, 1.1 and 1.3 m;
  ideal odometry). Each policy is R* with one (alpha, lambda); delta 3 J/m and rho 0.05
  throughout. The return distance is the distance from the switch away from driving to
  the switch back to it. No noise is injected into the cost feedback.
scenario: slip-rope
reference:
  - {mode: DRIVE, distance_m: 3.0}
policies:
  - {label: a0.1-l5, policy: {name: rstar, alpha: 0.1, delta: 3.0, lam: 5.0, rho: 0.05}}
  - {label: a0.1-l10, policy: {name: rstar, alpha: 0.1, delta: 3.0, lam: 10.0, rho: 0.05}}
  - {label: a0.1-l20, policy: {name: rstar, alpha: 0.1, delta: 3.0, lam: 20.0, rho: 0.05}}
  - {label: a0.2-l5, policy: {name: rstar, alpha: 0.2, delta: 3.0, lam: 5.0, rho: 0.05}}
  - {label: a0.2-l10, policy: {name: rstar, alpha: 0.2, delta: 3.0, lam: 10.0, rho: 0.05}}
  - {label: a0.2-l20, policy: {name: rstar, alpha: 0.2, delta: 3.0, lam: 20.0, rho: 0.05}}
  - {label: a0.3-l5, policy: {name: rstar, alpha: 0.3, delta: 3.0, lam: 5.0, rho: 0.05}}
  - {label: a0.3-l10, policy: {name: rstar, alpha: 0.3, delta: 3.0, lam: 10.0, rho: 0.05}}
  - {label: a0.3-l20, policy: {name: rstar, alpha: 0.3, delta: 3.0, lam: 20.0, rho: 0.05}}
noise_levels:
  - name: none
runs: 20
master_seed: 20190302
loop: {chunk_runs: 20, trace_runs: 5}
bounds:
  - name: slip-triggers-a-switch
    kind: leaves
    policies: [a0.1-l5, a0.1-l10, a0.1-l20, a0.2-l5, a0.2-l10, a0.2-l20, a0.3-l5, a0.3-l10,
               a0.3-l20]
  - name: completes
    kind: completes
    policies: [a0.1-l5, a0.1-l10, a0.1-l20, a0.2-l5, a0.2-l10, a0.2-l20, a0.3-l5, a0.3-l10,
               a0.3-l20]
  - name: returns-within-2.5m
    kind: return
    policies: [a0.1-l5, a0.1-l10, a0.1-l20, a0.2-l5, a0.2-l10, a0.2-l20, a0.3-l5, a0.3-l10,
               a0.3-l20]
    max_m: 2.5
