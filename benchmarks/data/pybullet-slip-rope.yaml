# Seed 002's slip-recovery sol on the PyBullet robot: the same 3 m drive as
# sequences/sol-0001-drive.yaml, with the lower bounds C-bar this simulation measures on
# firm ground uplinked first (README, pybullet section: J/m per mode), and a sol energy
# budget that covers the physics robot's posture transitions (1-3 kJ each). Since the
# graph is calibrated on PyBullet (benchmarks/calibrate_pybullet.py) these equal its C-bar. Run:
#   rstar uplink benchmarks/data/pybullet-slip-rope.yaml --plant pybullet --scenario slip-rope
sequence: sol-0901-pybullet-slip-rope
sol: 901
dictionary: {name: robosimian, version: 1}
description: Drive 3 m on the slip rope with physics-measured lower bounds.
budgets: {energy_j: 60000.0, duration_s: 3600.0}
commands:
  - cmd: RSTAR_SET_LOWER_BOUND
    args: {mode: DRIVE, value_j_per_m: 29.6}
  - cmd: RSTAR_SET_LOWER_BOUND
    args: {mode: INCHWORM, value_j_per_m: 2640.0}
  - cmd: RSTAR_SET_LOWER_BOUND
    args: {mode: SCULL, value_j_per_m: 1150.0}
  - cmd: RSTAR_SET_LOWER_BOUND
    args: {mode: WALK, value_j_per_m: 9230.0}
  - cmd: GOTO_POSTURE
    args: {posture: DRIVE_STANCE}
  - cmd: TRAVERSE
    args: {distance_m: 3.0, mode: DRIVE}
  - cmd: DOWNLINK
    args: {product: SUMMARY}
