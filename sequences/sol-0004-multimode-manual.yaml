# The MANUAL version of sol-0003-multimode: the same 3 m and the same modes, with every
# mode switch, articulation toggle, gain change and per-mode distance goal sent from the
# ground. Seed 002 (section 4): without on-board decisions about 16 commands per metre;
# with them, one per segment. Pattern: per segment a GOTO_POSTURE and articulation on;
# per 0.2 m piece (a whole number of every mode's unit step) the gains for the terrain
# and a distance goal; articulation off at the segment's end.
# 47 commands for 3 m (15.7 per metre) against 7 in sol-0003-multimode.
sequence: sol-0004-multimode-manual
sol: 4
dictionary: {name: robosimian, version: 1}
description: Manual twin of sol-0003-multimode (no on-board mode decisions).
commands:
  - cmd: GOTO_POSTURE
    args: {posture: DRIVE_STANCE}
  - cmd: SET_ARTICULATION
    args: {enabled: true}
  - cmd: SET_CONTROLLER_GAINS
    args: {mode: DRIVE, kp: 400.0, kd: 20.0}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: DRIVE, distance_m: 0.2}
  - cmd: SET_CONTROLLER_GAINS
    args: {mode: DRIVE, kp: 425.0, kd: 20.0}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: DRIVE, distance_m: 0.2}
  - cmd: SET_CONTROLLER_GAINS
    args: {mode: DRIVE, kp: 400.0, kd: 20.0}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: DRIVE, distance_m: 0.2}
  - cmd: SET_CONTROLLER_GAINS
    args: {mode: DRIVE, kp: 425.0, kd: 20.0}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: DRIVE, distance_m: 0.2}
  - cmd: SET_CONTROLLER_GAINS
    args: {mode: DRIVE, kp: 400.0, kd: 20.0}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: DRIVE, distance_m: 0.2}
  - cmd: SET_ARTICULATION
    args: {enabled: false}
  - cmd: GOTO_POSTURE
    args: {posture: INCHWORM_STANCE}
  - cmd: SET_ARTICULATION
    args: {enabled: true}
  - cmd: SET_CONTROLLER_GAINS
    args: {mode: INCHWORM, kp: 800.0, kd: 40.0}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: INCHWORM, distance_m: 0.2}
  - cmd: SET_CONTROLLER_GAINS
    args: {mode: INCHWORM, kp: 825.0, kd: 40.0}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: INCHWORM, distance_m: 0.2}
  - cmd: SET_CONTROLLER_GAINS
    args: {mode: INCHWORM, kp: 800.0, kd: 40.0}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: INCHWORM, distance_m: 0.2}
  - cmd: SET_ARTICULATION
    args: {enabled: false}
  - cmd: GOTO_POSTURE
    args: {posture: SCULL_STANCE}
  - cmd: SET_ARTICULATION
    args: {enabled: true}
  - cmd: SET_CONTROLLER_GAINS
    args: {mode: SCULL, kp: 900.0, kd: 45.0}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: SCULL, distance_m: 0.2}
  - cmd: SET_CONTROLLER_GAINS
    args: {mode: SCULL, kp: 925.0, kd: 45.0}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: SCULL, distance_m: 0.2}
  - cmd: SET_ARTICULATION
    args: {enabled: false}
  - cmd: GOTO_POSTURE
    args: {posture: WALK_STANCE}
  - cmd: SET_ARTICULATION
    args: {enabled: true}
  - cmd: SET_CONTROLLER_GAINS
    args: {mode: WALK, kp: 1200.0, kd: 60.0}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: WALK, distance_m: 0.2}
  - cmd: SET_ARTICULATION
    args: {enabled: false}
  - cmd: GOTO_POSTURE
    args: {posture: DRIVE_STANCE}
  - cmd: SET_ARTICULATION
    args: {enabled: true}
  - cmd: SET_CONTROLLER_GAINS
    args: {mode: DRIVE, kp: 400.0, kd: 20.0}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: DRIVE, distance_m: 0.2}
  - cmd: SET_CONTROLLER_GAINS
    args: {mode: DRIVE, kp: 425.0, kd: 20.0}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: DRIVE, distance_m: 0.2}
  - cmd: SET_CONTROLLER_GAINS
    args: {mode: DRIVE, kp: 400.0, kd: 20.0}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: DRIVE, distance_m: 0.2}
  - cmd: SET_CONTROLLER_GAINS
    args: {mode: DRIVE, kp: 425.0, kd: 20.0}
  - cmd: SET_DISTANCE_GOAL
    args: {mode: DRIVE, distance_m: 0.2}
  - cmd: SET_ARTICULATION
    args: {enabled: false}
  - cmd: GOTO_POSTURE
    args: {posture: STOWED}
  - cmd: DOWNLINK
