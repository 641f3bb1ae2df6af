# A 10 m traverse over firm ground, ice, loose regolith, rubble and a slope.
# Where a mode slips its speed drops and, at near-constant power, its J/m rises by about
# the inverse: cost_factor ~ 1 / speed_factor (seed 002: energy efficiency tracks odometry).
# Where the wheels dig in or snag (regolith, rubble) driving nearly stalls and its J/m goes
# the way of a rope-pulled drive step (~330x its firm C-bar on the PyBullet robot, whose
# driving is ~90x cheaper than inch-worming): cost_factors of 60-150 make it dearer than
# the limb modes there, as the description says.
scenario: mixed-terrain
description: >-
  Firm ground, then ice (wheels spin: driving slows and gets dear, inch-worming holds),
  loose regolith (driving sinks and is dearer than inch-worming), rubble (driving and
  inch-worming snag; sculling pays), a 2 degree firm slope (climbing adds weight x
  sin(slope) / efficiency J/m to every mode), and firm ground to the end.
length_m: 10.0
surfaces:
  firm:
    friction: 0.8
    modes:
      DRIVE: {cost_factor: 1.0, speed_factor: 1.0}
      INCHWORM: {cost_factor: 1.0, speed_factor: 1.0}
      SCULL: {cost_factor: 1.0, speed_factor: 1.0}
      WALK: {cost_factor: 1.0, speed_factor: 1.0}
  ice:
    friction: 0.1
    modes:
      DRIVE: {cost_factor: 3.3, speed_factor: 0.3}
      INCHWORM: {cost_factor: 1.25, speed_factor: 0.8}
      SCULL: {cost_factor: 2.0, speed_factor: 0.5}
      WALK: {cost_factor: 1.4, speed_factor: 0.7}
  loose-regolith:
    friction: 0.4
    modes:
      DRIVE: {cost_factor: 150.0, speed_factor: 0.2}
      INCHWORM: {cost_factor: 1.2, speed_factor: 0.85}
      SCULL: {cost_factor: 1.1, speed_factor: 0.9}
      WALK: {cost_factor: 1.3, speed_factor: 0.75}
  rubble:
    friction: 0.9
    modes:
      DRIVE: {cost_factor: 60.0, speed_factor: 0.3}
      INCHWORM: {cost_factor: 1.8, speed_factor: 0.6}
      SCULL: {cost_factor: 1.1, speed_factor: 0.9}
      WALK: {cost_factor: 1.0, speed_factor: 1.0}
  firm-slope:
    description: firm ground on the slope; the climb is added from slope_deg
    friction: 0.8
    modes:
      DRIVE: {cost_factor: 1.1, speed_factor: 0.9}
      INCHWORM: {cost_factor: 1.0, speed_factor: 1.0}
      SCULL: {cost_factor: 1.0, speed_factor: 1.0}
      WALK: {cost_factor: 1.0, speed_factor: 1.0}
segments:
  - {from_m: 0.0, surface: firm}
  - {from_m: 2.0, surface: ice}
  - {from_m: 3.5, surface: loose-regolith}
  - {from_m: 5.5, surface: rubble}
  - {from_m: 6.5, surface: firm-slope, slope_deg: 2.0}
  - {from_m: 8.0, surface: firm}
noise:
  odometry_rel: 0.02
  odometry_abs_m: 0.0005
  energy_rel: 0.03
