# The expert operator's rules (seed 000's "manual control"): what each mode can climb, with
# the operator's margin. One home for every threshold of rstar_exec/learn/expert.py.
#
# Capabilities are today's measured behaviour on PyBullet (docs/learning.md, "The expert"),
# each mode driven alone over the shipped obstacles (benchmarks/bench_learn_expert_modes.py):
# - DRIVE rolls up and down train-shoal's 10 deg ramps (0.10 m slab), slowing to half
#   speed on the incline, and stalls ("stuck") at train-pallet's 0.144 m edge;
# - INCHWORM, SCULL and WALK also stall at the pallet's edge today (the gaits are
#   flat-tuned; issue 17 measures the full sweep), so no mode is given 0.144 m;
# - the smaller obstacles (logs of 0.10-0.18 m, rocks up to 0.25 m) are above DRIVE's
#   step and are given to WALK, the mode built to step (its rise is the gaits' design
#   figure, not yet a measured one).
# Units: metres and degrees. A rule holds for a mode when the obstacle's figure is at most
# margin x capability.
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
  margin: 0.8             # the operator keeps 20 % below what a mode was seen to do
  min_run_m: 0.6          # a mode kept for less than this is merged into its neighbours
  modes:                  # rise/drop: step up/down (m); slope: along (deg); cross: across (deg)
    DRIVE: {rise_m: 0.05, drop_m: 0.05, slope_deg: 12.0, cross_deg: 10.0}
    INCHWORM: {rise_m: 0.05, drop_m: 0.05, slope_deg: 15.0, cross_deg: 10.0}
    SCULL: {rise_m: 0.05, drop_m: 0.05, slope_deg: 10.0, cross_deg: 10.0}
    WALK: {rise_m: 0.12, drop_m: 0.15, slope_deg: 12.0, cross_deg: 12.0}
