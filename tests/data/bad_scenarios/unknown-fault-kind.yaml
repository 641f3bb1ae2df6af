# expect: scenario-schema
# message: unknown fault kind 'locked' in faults[0]; expected one of locked-wheel, nan-odometry, nan-power, joint-tracking; did you mean 'locked-wheel'?
# at: kind: locked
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
faults:
  - {kind: locked, at_m: 1.0}
