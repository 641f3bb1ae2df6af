# Multi-mode traverse with on-board decisions: one TRAVERSE per terrain segment, each
# naming the reference mode; the executive does the posture transitions (3 m in all).
sequence: sol-0003-multimode
sol: 3
dictionary: {name: robosimian, version: 1}
description: 3 m over firm ground, soft sand, a rubble patch and firm ground again.
commands:
  - cmd: TRAVERSE
    args: {distance_m: 1.0, mode: DRIVE}
  - cmd: TRAVERSE
    args: {distance_m: 0.6, mode: INCHWORM}
  - cmd: TRAVERSE
    args: {distance_m: 0.4, mode: SCULL}
  - cmd: TRAVERSE
    args: {distance_m: 0.2, mode: WALK}
  - cmd: TRAVERSE
    args: {distance_m: 0.8, mode: DRIVE}
  - cmd: GOTO_POSTURE
    args: {posture: STOWED}
  - cmd: DOWNLINK
