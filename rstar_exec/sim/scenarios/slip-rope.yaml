# Seed 002, section 5, "Slip Recovery Experiments": a drive on firm ground while an
# operator pulls the robot back with a rope, in discrete events, in the middle of the run.
# calibrated: pull progress/energy_factor measured on the PyBullet plant by benchmarks/calibrate_pybullet.py on 2026-12-15 15:30 UTC (350 N)
scenario: slip-rope
description: >-
  A 3 m drive on firm ground with three backward rope pulls in the middle (seed 002, Fig. 5
  to 7). PyBullet applies each pull as an external backward force of force_n newtons on the
  torso for duration_s seconds, from when the robot first reaches at_m. The surrogate's
  equivalent is the per-mode progress factor (the fraction of nominal progress a mode makes
  while pulled) and energy factor (its energy per step while pulled, as a multiple of
  nominal), both measured on the PyBullet robot. Wheels slip and the robot is dragged back
  when driving (negative), its back-driven wheel motors burning copper; inch-worming keeps
  progressing because one wheel pair always holds (docs/robot.md).
length_m: 3.0
surfaces:
  firm:
    description: the lab's firm floor
    friction: 0.8
    modes:
      DRIVE: {cost_factor: 1.0, speed_factor: 1.0}
      INCHWORM: {cost_factor: 1.0, speed_factor: 1.0}
      SCULL: {cost_factor: 1.0, speed_factor: 1.0}
      WALK: {cost_factor: 1.0, speed_factor: 1.0}
segments:
  - {from_m: 0.0, surface: firm}
slips:
  - kind: pull
    at_m: 0.9
    force_n: 350.0
    duration_s: 3.0
    progress: {DRIVE: -0.437, INCHWORM: 0.545, SCULL: 0.159, WALK: -6.21}
    energy_factor: {DRIVE: 14.8, INCHWORM: 2.2, SCULL: 3.86, WALK: 3.88}
  - kind: pull
    at_m: 1.1
    force_n: 350.0
    duration_s: 3.0
    progress: {DRIVE: -0.437, INCHWORM: 0.545, SCULL: 0.159, WALK: -6.21}
    energy_factor: {DRIVE: 14.8, INCHWORM: 2.2, SCULL: 3.86, WALK: 3.88}
  - kind: pull
    at_m: 1.3
    force_n: 350.0
    duration_s: 3.0
    progress: {DRIVE: -0.437, INCHWORM: 0.545, SCULL: 0.159, WALK: -6.21}
    energy_factor: {DRIVE: 14.8, INCHWORM: 2.2, SCULL: 3.86, WALK: 3.88}
noise:  # ideal odometry and power: the return distance is R*'s alone (see slip-rope-noisy)
  odometry_rel: 0.0
  odometry_abs_m: 0.0
  energy_rel: 0.0
