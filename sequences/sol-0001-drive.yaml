# Plain drive: one distance-independent command (seed 002, section 4), 3 m in DRIVE.
# The slip-rope experiment runs this sequence: R* may switch to INCHWORM while the
# rope pulls and must come back to DRIVE afterwards.
sequence: sol-0001-drive
sol: 1
dictionary: {name: robosimian, version: 1}
description: Drive 3 m on firm ground with DRIVE as the reference mode.
commands:
  - cmd: GOTO_POSTURE
    args: {posture: DRIVE_STANCE}
  - cmd: TRAVERSE
    args: {distance_m: 3.0, mode: DRIVE}
  - cmd: DOWNLINK
    args: {product: SUMMARY}
