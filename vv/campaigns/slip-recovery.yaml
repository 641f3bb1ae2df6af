# Seed 002, section 5, "Slip Recovery Experiments" (Fig. 5-7): drive 3 m while a rope pulls
# the robot back three times in the middle; R* should switch to inch-worming (driving got
# dear) and return to driving "after a certain distance (~2m)". The sweep over alpha and
# lambda shows how that distance depends on them.
campaign: slip-recovery
description: >-
  A 3 m DRIVE on slip-rope (firm ground, three 350 N pulls of 3 s from 0.9, 1.1 and 1.3 m;
  ideal odometry). Each policy is R* with one (alpha, lambda); delta 5,000 J/m and rho 0.05
  throughout (the cost scale is the PyBullet robot's: a pulled drive step costs ~9,800 J/m
  as R* sees it, inch-worming 7,060 J/m). The return distance is the distance from the switch away from driving to
  the switch back to it. No noise is injected into the cost feedback.
scenario: slip-rope
reference:
  - {mode: DRIVE, distance_m: 3.0}
policies:
  - {label: a0.1-l500, policy: {name: rstar, alpha: 0.1, delta: 5000.0, lam: 500.0, rho: 0.05}}
  - {label: a0.1-l750, policy: {name: rstar, alpha: 0.1, delta: 5000.0, lam: 750.0, rho: 0.05}}
  - {label: a0.1-l1500, policy: {name: rstar, alpha: 0.1, delta: 5000.0, lam: 1500.0, rho: 0.05}}
  - {label: a0.2-l500, policy: {name: rstar, alpha: 0.2, delta: 5000.0, lam: 500.0, rho: 0.05}}
  - {label: a0.2-l750, policy: {name: rstar, alpha: 0.2, delta: 5000.0, lam: 750.0, rho: 0.05}}
  - {label: a0.2-l1500, policy: {name: rstar, alpha: 0.2, delta: 5000.0, lam: 1500.0, rho: 0.05}}
  - {label: a0.3-l500, policy: {name: rstar, alpha: 0.3, delta: 5000.0, lam: 500.0, rho: 0.05}}
  - {label: a0.3-l750, policy: {name: rstar, alpha: 0.3, delta: 5000.0, lam: 750.0, rho: 0.05}}
  - {label: a0.3-l1500, policy: {name: rstar, alpha: 0.3, delta: 5000.0, lam: 1500.0, rho: 0.05}}
noise_levels:
  - name: none
runs: 20
master_seed: 20190302
loop: {chunk_runs: 20, trace_runs: 5}
bounds:
  - name: slip-triggers-a-switch
    kind: leaves
    policies: [a0.1-l500, a0.1-l750, a0.1-l1500, a0.2-l500, a0.2-l750, a0.2-l1500, a0.3-l500, a0.3-l750,
               a0.3-l1500]
  - name: completes
    kind: completes
    policies: [a0.1-l500, a0.1-l750, a0.1-l1500, a0.2-l500, a0.2-l750, a0.2-l1500, a0.3-l500, a0.3-l750,
               a0.3-l1500]
  - name: returns-within-2.5m
    kind: return
    policies: [a0.1-l500, a0.1-l750, a0.1-l1500, a0.2-l500, a0.2-l750, a0.2-l1500, a0.3-l500, a0.3-l750,
               a0.3-l1500]
    max_m: 2.5
