# Test set obstacle: shaped terrain for the PyBullet robot (terrain_geometry.py).
scenario: test-parallel-logs
description: >-
  test set: two parallel 0.25 m logs one robot-length apart (wheelbase 0.926 m + a wheel diameter = 1.17 m), seed 000's untraversable obstacle 5.
  The surrogate judges the shape by the capability table measured on PyBullet (docs/terrain.md, "What each mode can do").
length_m: 4.5
surfaces:
  firm:
    description: compacted soil or rock, the graph's ground
    friction: 0.8
    modes:
      DRIVE: {cost_factor: 1.0, speed_factor: 1.0}
      INCHWORM: {cost_factor: 1.0, speed_factor: 1.0}
      SCULL: {cost_factor: 1.0, speed_factor: 1.0}
      WALK: {cost_factor: 1.0, speed_factor: 1.0}
  concrete:
    description: cast concrete
    friction: 1.0
    modes:
      DRIVE: {cost_factor: 1.0, speed_factor: 1.0}
      INCHWORM: {cost_factor: 1.0, speed_factor: 1.0}
      SCULL: {cost_factor: 1.0, speed_factor: 1.0}
      WALK: {cost_factor: 1.0, speed_factor: 1.0}
  wood:
    description: pallet boards, dry
    friction: 0.6
    modes:
      DRIVE: {cost_factor: 1.0, speed_factor: 1.0}
      INCHWORM: {cost_factor: 1.0, speed_factor: 1.0}
      SCULL: {cost_factor: 1.0, speed_factor: 1.0}
      WALK: {cost_factor: 1.0, speed_factor: 1.0}
segments:
  - {from_m: 0.0, surface: firm}
terrain:
  x_max_m: 8.0
  features:
    - {kind: log, at_m: 1.6, diameter_m: 0.25}
    - {kind: log, at_m: 2.77, diameter_m: 0.25}
