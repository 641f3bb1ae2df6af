# expect: yaml-syntax
# message: not valid YAML: tab characters are not allowed for indentation in YAML; use spaces; no other check ran on this file
# at: 	firm:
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
