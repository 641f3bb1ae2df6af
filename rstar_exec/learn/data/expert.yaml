# The expert operator's rules (seed 000's "manual control"): how he reads the ground and how
# far he trusts a mode. One home for every threshold of rstar_exec/learn/expert.py.
#
# What each mode can get over is not written here: the operator reads the measured
# capability table, rstar_exec/sim/data/capability.yaml (benchmarks/bench_mode_capability.py
# on the PyBullet plant; docs/terrain.md, "What each mode can do"), so a new sweep changes
# his plans and nothing else. He sends a mode over an obstacle when its size is at most the
# largest size the mode was measured over along that axis, and at most `margin` x the
# smallest size it was measured failing at (docs/learning.md, "The expert").
# Units: metres and degrees.
expert:
  version: 1
  segment_m: 0.2          # one decision per 0.2 m: a whole number of every mode's unit step
  lookahead_m: 0.4        # the operator looks this far beyond the front wheels
  wheelbase_half_m: 0.6   # the footprint: rear to front wheels about the body centre
  track_half_m: 0.53      # wheel tracks at y = +-0.53 m (the model's stance)
  track_width_m: 0.24     # a wheel track's band across
  riser_run_m: 0.15       # a rise within this run is a step, not a ramp
  slope_run_m: 1.2        # slopes over the wheelbase: the incline the footprint takes
                          # (a step is a rise, not a slope: over 1.2 m a 0.144 m riser is 7 deg)
  margin: 0.8             # the operator keeps 20 % below the smallest size a mode failed at
  min_run_m: 0.6          # a mode kept for less than this is merged into its neighbours
