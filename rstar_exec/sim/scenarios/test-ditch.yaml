# Test set obstacle: shaped terrain for the PyBullet robot (terrain_geometry.py).
scenario: test-ditch
description: >-
  test set: a ditch 0.4 m wide and 0.2 m deep across the path.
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
    - {kind: ditch, at_m: 2.0, width_m: 0.4, depth_m: 0.2}
