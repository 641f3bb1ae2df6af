# The per-mode capability table the surrogate reads (rstar_exec/sim/capability.py):
# per mode and axis, the outcome measured on the PyBullet plant at each swept size
# (over, stuck or the fault kind). Units: AXIS_UNITS in capability.py.
# calibrated: written by benchmarks/bench_mode_capability.py --write-table on 2026-12-22
source: benchmarks/bench_mode_capability.py, 2026-12-22
DRIVE:
  step-up: {cells: [{size: 0.08, outcome: stuck}, {size: 0.144, outcome: stuck}, {size: 0.2, outcome: stuck}, {size: 0.3, outcome: stuck}, {size: 0.4, outcome: stuck}]}
  step-down: {cells: [{size: 0.1, outcome: over}, {size: 0.2, outcome: implausible-motion}, {size: 0.4, outcome: implausible-motion}, {size: 0.6, outcome: implausible-motion}]}
  ramp: {cells: [{size: 10.0, outcome: over}, {size: 20.0, outcome: joint-tracking}, {size: 30.0, outcome: stuck}]}
  side-slope: {cells: [{size: 10.0, outcome: stuck}, {size: 20.0, outcome: stuck}, {size: 30.0, outcome: stuck}]}
  log: {cells: [{size: 0.1, outcome: stuck}, {size: 0.18, outcome: stuck}, {size: 0.25, outcome: stuck}]}
  ditch: {cells: [{size: 0.2, outcome: stuck}, {size: 0.4, outcome: implausible-motion}]}
  rubble: {cells: [{size: 3.0, outcome: stuck}, {size: 6.0, outcome: stuck}]}
  track-box: {cells: [{size: 0.144, outcome: stuck}, {size: 0.25, outcome: stuck}]}
INCHWORM:
  step-up: {cells: [{size: 0.08, outcome: stuck}, {size: 0.144, outcome: stuck}, {size: 0.2, outcome: stuck}, {size: 0.3, outcome: stuck}, {size: 0.4, outcome: stuck}]}
  step-down: {cells: [{size: 0.1, outcome: over}, {size: 0.2, outcome: over}, {size: 0.4, outcome: fall}, {size: 0.6, outcome: fall}]}
  ramp: {cells: [{size: 10.0, outcome: over}, {size: 20.0, outcome: over}, {size: 30.0, outcome: joint-tracking}]}
  side-slope: {cells: [{size: 10.0, outcome: over}, {size: 20.0, outcome: over}, {size: 30.0, outcome: joint-tracking}]}
  log: {cells: [{size: 0.1, outcome: stuck}, {size: 0.18, outcome: stuck}, {size: 0.25, outcome: stuck}]}
  ditch: {cells: [{size: 0.2, outcome: stuck}, {size: 0.4, outcome: stuck}]}
  rubble: {cells: [{size: 3.0, outcome: over}, {size: 6.0, outcome: over}]}
  track-box: {cells: [{size: 0.144, outcome: over}, {size: 0.25, outcome: over}]}
SCULL:
  step-up: {cells: [{size: 0.08, outcome: over}, {size: 0.144, outcome: stuck}, {size: 0.2, outcome: implausible-motion}, {size: 0.3, outcome: stuck}, {size: 0.4, outcome: stuck}]}
  step-down: {cells: [{size: 0.1, outcome: over}, {size: 0.2, outcome: implausible-motion}, {size: 0.4, outcome: tip-over}, {size: 0.6, outcome: tip-over}]}
  ramp: {cells: [{size: 10.0, outcome: stuck}, {size: 20.0, outcome: stuck}, {size: 30.0, outcome: stuck}]}
  side-slope: {cells: [{size: 10.0, outcome: over}, {size: 20.0, outcome: stuck}, {size: 30.0, outcome: stuck}]}
  log: {cells: [{size: 0.1, outcome: stuck}, {size: 0.18, outcome: stuck}, {size: 0.25, outcome: stuck}]}
  ditch: {cells: [{size: 0.2, outcome: stuck}, {size: 0.4, outcome: stuck}]}
  rubble: {cells: [{size: 3.0, outcome: stuck}, {size: 6.0, outcome: stuck}]}
  track-box: {cells: [{size: 0.144, outcome: implausible-motion}, {size: 0.25, outcome: stuck}]}
WALK:
  step-up: {cells: [{size: 0.08, outcome: stuck}, {size: 0.144, outcome: over}, {size: 0.2, outcome: over}, {size: 0.3, outcome: joint-tracking}, {size: 0.4, outcome: stuck}]}
  step-down: {cells: [{size: 0.1, outcome: joint-tracking}, {size: 0.2, outcome: joint-tracking}, {size: 0.4, outcome: joint-tracking}, {size: 0.6, outcome: tip-over}]}
  ramp: {cells: [{size: 10.0, outcome: over}, {size: 20.0, outcome: joint-tracking}, {size: 30.0, outcome: joint-tracking}]}
  side-slope: {cells: [{size: 10.0, outcome: over}, {size: 20.0, outcome: off-map}, {size: 30.0, outcome: joint-tracking}]}
  log: {cells: [{size: 0.1, outcome: over}, {size: 0.18, outcome: fall}, {size: 0.25, outcome: joint-tracking}]}
  ditch: {cells: [{size: 0.2, outcome: joint-tracking}, {size: 0.4, outcome: implausible-motion}]}
  rubble: {cells: [{size: 3.0, outcome: stuck}, {size: 6.0, outcome: joint-tracking}]}
  track-box: {cells: [{size: 0.144, outcome: joint-tracking}, {size: 0.25, outcome: implausible-motion}]}
