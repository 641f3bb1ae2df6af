# Firm ground where a wheel locks at 1.0 m (driving and inch-worming both roll wheels) and
# odometry drops out once at 0.5 m: for exercising fault protection.
scenario: locked-wheel
description: >-
  Flat firm ground. At 0.5 m one mobility step reports NaN odometry; from 1.0 m on every
  DRIVE or INCHWORM step reports the locked-wheel fault and makes no progress.
length_m: 100.0
surfaces:
  firm:
    friction: 0.8
    modes:
      DRIVE: {cost_factor: 1.0, speed_factor: 1.0}
      INCHWORM: {cost_factor: 1.0, speed_factor: 1.0}
      SCULL: {cost_factor: 1.0, speed_factor: 1.0}
      WALK: {cost_factor: 1.0, speed_factor: 1.0}
segments:
  - {from_m: 0.0, surface: firm}
faults:
  - {kind: nan-odometry, at_m: 0.5, count: 1}
  - {kind: locked-wheel, at_m: 1.0, count: null, modes: [DRIVE, INCHWORM]}
