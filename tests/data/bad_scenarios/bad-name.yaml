# expect: scenario-schema
# message: scenario: 'Bad' must be lowercase letters, digits, '_' and '-', starting with a lowercase letter
# at: scenario: Bad
scenario: Bad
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
  - {from_m: 0.0, surface: firm}
