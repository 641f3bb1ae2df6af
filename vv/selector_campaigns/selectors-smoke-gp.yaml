# Selector campaign, smoke size, with seed 001's GP product: R*, LEARNED and GUARDED over
# 3 m of one test obstacle (the ditch at 2.0 m), clean senses and one noisy cell, one seed.
# `rstar vv selectors selectors-smoke-gp --out DIR` (docs/vv.md, "Selector campaigns").
campaign: selectors-smoke-gp
description: >-
  RSTAR, LEARNED and GUARDED (seed 001's GP Q fitted from the shipped small dataset in
  the campaign's setup: a graded gate) over 3 m of test-ditch,
  clean and with DEM noise, dropped scans, random occlusion and IMU noise.
scenarios:
  - {scenario: test-ditch, length_m: 3.0}
selectors: [RSTAR, LEARNED, GUARDED]
start_mode: DRIVE
product: {fit: ../../rstar_exec/learn/data/dataset-small, learner: gp}
noise:
  - {name: clean}
  - name: noisy
    dem_sigma_m: 0.02
    drop_probability: 0.2
    imu_noise_rad: 0.005
    occlusion: {kind: random, fraction: 0.2}
seeds: [1]
timeout_s: 900
bounds: {energy_margin_rel: 0.10, dem_reach_m: 2.35, complete_fraction: 0.95}
