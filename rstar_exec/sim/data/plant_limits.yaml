# Limits of the PyBullet plant's in-primitive guards (rstar_exec/sim/pybullet/transition_guard.py):
# on shaped ground a primitive is stopped where it is (limbs held, all wheels braked) and
# faulted when one trips. Measured 2026-12-22 with
#   flock /tmp/rstar-physics.lock python benchmarks/bench_transition_guard.py [...]
# over 144 normal transitions (those whose end-of-transition posture check passed: all 14 of
# the graph on flat heightfield ground, and at the first feature -0.6 m and at it on each of
# the 8 shipped obstacle scenarios, plus the train-shoal episode 8's own) against 30 that
# failed the posture check, and the episode's failing HIGH_TO_DRIVE (docs/robot.md).
transition_guard:
  # the guards sample the world every this many physics ticks (10 x 2 ms: 50 Hz)
  every_ticks: 10
  # transition-drift: the body's largest sideways drift (across the heading it started
  # with) beyond this. Normal transitions drift sideways up to 0.398 m (HIGH_TO_WALK on
  # test-mound-side-slope's 12-degree side slope; HIGH_TO_DRIVE on flat ground 0.317 m: the
  # track's widening turns the body up to 0.71 rad); the least of those that failed and
  # slid 0.553 m (HIGH_TO_DRIVE at train-shoal's ramp foot), the episode's failing one
  # 0.934 m. The limit sits halfway: 0.077 m (19 %) above the worst normal drift.
  lateral_drift_m: 0.475
  # off-map: any wheel centre or the body's centre closer than this to the terrain map's
  # edge (or past it). Normal transitions keep every wheel >= 0.258 m inside (a margin of
  # 0.158 m to this line); the episode's failing HIGH_TO_DRIVE reaches it 4.6 s into the
  # 6 s transition, level (roll -0.001, pitch -0.092 rad on the ramp's foot), where
  # unguarded its front-left wheel ran off the edge at 4.95 s and it tipped (tilt 0.72 rad).
  off_map_margin_m: 0.1
  # measurement only (no guard): a held wheel below this counts as unloaded. Normal
  # transitions leave a held wheel unloaded for up to 3.48 s on end (HIGH_TO_DRIVE on
  # train-pallet's box), longer than the failing one (0.82 s): no margin, so no guard.
  unloaded_n: 20.0
