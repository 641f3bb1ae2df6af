# A small valid graph for the feasibility rules of the checker: its safe posture is
# PARKED (no STOWED), and it has only DRIVE and INCHWORM: WALK_STANCE, the WALK mode and
# IMU_CALIBRATE's precondition posture STOWED are all out of reach.
graph: parked
version: 1
modes: [DRIVE, INCHWORM]
postures:
  - name: PARKED
    safe: true
    joints: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  - name: DRIVE_STANCE
    mode: DRIVE
    joints: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  - name: INCHWORM_STANCE
    mode: INCHWORM
    joints: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
primitives:
  - {name: DRIVE_STEP, kind: mobility, mode: DRIVE, from_posture: DRIVE_STANCE,
     to_posture: DRIVE_STANCE, distance_m: 0.1, duration_s: 2.0, energy_j: 1.2,
     lower_bound_j_per_m: 12.0}
  - {name: INCHWORM_STEP, kind: mobility, mode: INCHWORM, from_posture: INCHWORM_STANCE,
     to_posture: INCHWORM_STANCE, distance_m: 0.2, duration_s: 6.0, energy_j: 9.0,
     lower_bound_j_per_m: 45.0}
  - {name: UNPARK, kind: transition, from_posture: PARKED, to_posture: DRIVE_STANCE,
     duration_s: 10.0, energy_j: 30.0}
  - {name: PARK, kind: transition, from_posture: DRIVE_STANCE, to_posture: PARKED,
     duration_s: 10.0, energy_j: 20.0}
  - {name: DRIVE_TO_INCHWORM, kind: transition, from_posture: DRIVE_STANCE,
     to_posture: INCHWORM_STANCE, duration_s: 8.0, energy_j: 24.0}
  - {name: INCHWORM_TO_DRIVE, kind: transition, from_posture: INCHWORM_STANCE,
     to_posture: DRIVE_STANCE, duration_s: 8.0, energy_j: 24.0}
