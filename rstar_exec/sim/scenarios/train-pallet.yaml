# Training (seed 000 spirit) obstacle: shaped terrain for the PyBullet robot (terrain_geometry.py).
scenario: train-pallet
description: >-
  training (seed 000 spirit): one EUR pallet (1.2 x 0.8 x 0.144 m) under the left wheel track, so the left wheels climb it and the body rolls.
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
    - {kind: box, at_m: 1.5, y_m: 0.6, length_m: 1.2, width_m: 0.8, height_m: 0.144, surface: wood}
