# expect: scenario-schema
# message: surfaces.firm.friction: must be at most 2 (got 5.0)
# at: friction: 5.0
scenario: bad
length_m: 10.0
surfaces:
  firm:
    friction: 5.0
    modes:
      DRIVE: {cost_factor: 1.0, speed_factor: 1.0}
      INCHWORM: {cost_factor: 1.0, speed_factor: 1.0}
      SCULL: {cost_factor: 1.0, speed_factor: 1.0}
      WALK: {cost_factor: 1.0, speed_factor: 1.0}
segments:
  - {from_m: 0.0, surface: firm}
