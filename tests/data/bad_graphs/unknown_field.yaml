# expect: graph-unknown-field
# a misspelt field
graph: mini
version: 1
modes: [DRIVE, WALK]
postures:
  - name: STOWED
    safe: true
    joints: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  - name: DRIVE_STANCE
    mode: DRIVE
    joints: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  - name: WALK_STANCE
    mode: WALK
    joints: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
primitives:
  - name: DRIVE_STEP
    kind: mobility
    mode: DRIVE
    from_posture: DRIVE_STANCE
    to_posture: DRIVE_STANCE
    distance_m: 0.1
    duration_s: 2.0
    energy_j: 1.2
    lower_bound_j_per_m: 12.0
  - name: WALK_STEP
    kind: mobility
    mode: WALK
    from_posture: WALK_STANCE
    to_posture: WALK_STANCE
    distance_m: 0.1
    duration_s: 10.0
    energy_j: 14.0
    lower_bound_j_per_m: 140.0
  - name: UNSTOW
    kind: transition
    from_posture: STOWED
    to_posture: DRIVE_STANCE
    duration_s: 10.0
    energy_j: 30.0
  - name: STOW
    kind: transition
    from_posture: DRIVE_STANCE
    to_posture: STOWED
    duration_s: 10.0
    energy_j: 20.0
    enrgy_j: 20.0  # here
  - name: DRIVE_TO_WALK
    kind: transition
    from_posture: DRIVE_STANCE
    to_posture: WALK_STANCE
    duration_s: 5.0
    energy_j: 12.0
  - name: WALK_TO_DRIVE
    kind: transition
    from_posture: WALK_STANCE
    to_posture: DRIVE_STANCE
    duration_s: 5.0
    energy_j: 12.0
