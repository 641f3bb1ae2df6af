# expect: scenario-schema
# message: unknown slip kind 'pul' in slips[0]; expected one of pull, patch; did you mean 'pull'?
# at: kind: pul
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
  - {from_m: 0.0, surface: firm}
slips:
  - {kind: pul, at_m: 1.0, length_m: 1.0, progress: {DRIVE: 0.5}}
