# expect: scenario-schema
# message: unknown field 'slope' in segments[0]; did you mean 'slope_deg'?
# at: slope: 3.0
scenario: bad
length_m: 10.0
surfaces:
  firm:
    friction: 0.8
    modes:
      DRIVE: {cost_factor: 1.0, speed_factor: 1.0}
      INCHWORM: {cost_factor: 1.0, speed_factor: 1.0}
      SCULL: {cost_factor: 1.0, speed_factor: 1.0}
      WALK: {cost_factor: 1.0, speed_factor: 1.0}
segments:
  - {from_m: 0.0, surface: firm, slope: 3.0}
