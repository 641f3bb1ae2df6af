# Training (seed 000 spirit) obstacle: shaped terrain for the PyBullet robot (terrain_geometry.py).
scenario: train-shoal
description: >-
  training (seed 000 spirit): a concrete shoal, a 0.10 m slab with 10-degree ramps up and down, across the whole width.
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
  - {from_m: 1.5, surface: concrete}
  - {from_m: 4.034, surface: firm}
terrain:
  x_max_m: 8.0
  features:
    - {kind: ramp, at_m: 1.5, length_m: 0.567, angle_deg: 10.0}
    - {kind: ramp, at_m: 3.467, length_m: 0.567, angle_deg: -10.0}
