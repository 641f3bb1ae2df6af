# Training (seed 000 spirit) obstacle: shaped terrain for the PyBullet robot (terrain_geometry.py).
scenario: train-pallet-stairs
description: >-
  training (seed 000 spirit): three layers of EUR pallets (0.144 m each) laid across the whole track, stepping up every 0.8 m to 0.432 m.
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
    - {kind: box, at_m: 1.5, length_m: 2.4, width_m: 2.4, height_m: 0.144, surface: wood}
    - {kind: box, at_m: 2.3, length_m: 1.6, width_m: 2.4, height_m: 0.144, surface: wood}
    - {kind: box, at_m: 3.1, length_m: 0.8, width_m: 2.4, height_m: 0.144, surface: wood}
