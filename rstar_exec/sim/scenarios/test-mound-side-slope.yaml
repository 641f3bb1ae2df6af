# Test set obstacle: shaped terrain for the PyBullet robot (terrain_geometry.py).
scenario: test-mound-side-slope
description: >-
  test set: a 12-degree cross slope over 2 m with a smooth 0.25 m mound on its high side.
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
    - {kind: side-slope, at_m: 1.2, length_m: 2.5, angle_deg: 12.0, transition_m: 0.4}
    - {kind: mound, at_m: 2.5, y_m: 0.5, radius_m: 0.9, height_m: 0.25}
