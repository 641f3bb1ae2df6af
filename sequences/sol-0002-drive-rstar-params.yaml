# A drive with an R* parameter change: longer memory, weaker latch, and a fresher prior
# for inch-worming before the traverse.
sequence: sol-0002-drive-rstar-params
sol: 2
dictionary: {name: robosimian, version: 1}
description: Re-tune R* (alpha, lambda, a lower bound) and drive 3 m.
budgets: {energy_j: 30000.0, duration_s: 1800.0}
commands:
  - cmd: RSTAR_RESET_BOUNDS
    ack_hazard: "sol 1 bounds were learned on the slip rope; start from the verified figures"
  - cmd: RSTAR_SET_PARAMS
    args: {alpha: 0.05, lambda: 600.0}
  - cmd: RSTAR_SET_LOWER_BOUND
    args: {mode: INCHWORM, value_j_per_m: 2400.0}
  - cmd: GOTO_POSTURE
    args: {posture: DRIVE_STANCE}
  - cmd: TRAVERSE
    args: {distance_m: 3.0, mode: DRIVE}
  - cmd: DOWNLINK
    args: {product: ALL, priority: 2, label: rstar retune}
