# Firm, level ground all the way: every mode at the feasibility graph's nominal figures.
scenario: flat
description: >-
  Firm, level ground (friction 0.8, docs/robot.md). Every surface figure is a multiple of
  the feasibility graph's nominal one, so on this scenario each mode costs exactly its
  graph lower bound C-bar (J/m) and moves at its unit primitive's speed.
length_m: 100.0
surfaces:
  firm:
    description: compacted soil or rock, the ground the graph's figures were verified on
    friction: 0.8
    modes:
      DRIVE: {cost_factor: 1.0, speed_factor: 1.0}
      INCHWORM: {cost_factor: 1.0, speed_factor: 1.0}
      SCULL: {cost_factor: 1.0, speed_factor: 1.0}
      WALK: {cost_factor: 1.0, speed_factor: 1.0}
segments:
  - {from_m: 0.0, surface: firm}
noise:
  odometry_rel: 0.0
  odometry_abs_m: 0.0
  energy_rel: 0.0
