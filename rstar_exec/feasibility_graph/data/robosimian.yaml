# The default RoboSimian feasibility graph (seed 002, section 4, Fig. 4).
#
# Postures are nodes, primitives are edges. Joint targets: 32 values, limb by limb
# FR, RR, RL, FL, joints 1-7 then the wheel slot 8 (0 in a posture), radians.
# Symmetry for joints 1-7: FL = -FR and RR = -RL; RL = FR except in SCULL_STANCE, whose
# rear limbs have their own crouch values (docs/robot.md).
# Energies and C-bar are the PyBullet robot's, measured on firm ground (the line below says
# when; re-run `python benchmarks/calibrate_pybullet.py --write` after a gait change); the
# durations are the gaits' commanded times. A mobility primitive's energy_j is
# lower_bound_j_per_m x distance_m (its unit distance).
# calibrated: figures measured on the PyBullet plant by benchmarks/calibrate_pybullet.py on 2026-12-15 15:30 UTC (flat, dt 0.002 s)
graph: robosimian
version: 1
description: RoboSimian postures, unit mobility steps in four modes, and the posture transitions between them.
modes: [DRIVE, INCHWORM, SCULL, WALK]
postures:
  - name: STOWED
    safe: true
    description: "Safe posture: body resting on the belly sled, limbs folded, wheels off the ground."
    joints: [
      0.031, 2.350, -1.800, -1.600, 0.996, -1.950, 1.884, 0.000,  # FR
      -0.031, -2.350, 1.800, 1.600, -0.996, 1.950, -1.884, 0.000,  # RR
      0.031, 2.350, -1.800, -1.600, 0.996, -1.950, 1.884, 0.000,  # RL
      -0.031, -2.350, 1.800, 1.600, -0.996, 1.950, -1.884, 0.000]  # FL
  - name: CROUCH
    description: "Body just off the sled, limbs half folded; the way between stowed and standing."
    joints: [
      0.147, 1.856, -1.090, -1.496, 1.284, -1.134, 1.728, 0.000,  # FR
      -0.147, -1.856, 1.090, 1.496, -1.284, 1.134, -1.728, 0.000,  # RR
      0.147, 1.856, -1.090, -1.496, 1.284, -1.134, 1.728, 0.000,  # RL
      -0.147, -1.856, 1.090, 1.496, -1.284, 1.134, -1.728, 0.000]  # FL
  - name: DRIVE_STANCE
    mode: DRIVE
    description: "Drive stance: RoboSimian's home footprint (wheel bottoms 0.831 m below the torso origin, track 1.486 m, wheelbase 0.926 m), our joint values."
    joints: [
      -0.261, 1.502, -0.783, -1.324, 1.422, -0.792, 1.327, 0.000,  # FR
      0.261, -1.502, 0.783, 1.324, -1.422, 0.792, -1.327, 0.000,  # RR
      -0.261, 1.502, -0.783, -1.324, 1.422, -0.792, 1.327, 0.000,  # RL
      0.261, -1.502, 0.783, 1.324, -1.422, 0.792, -1.327, 0.000]  # FL
  - name: INCHWORM_STANCE
    mode: INCHWORM
    description: "Inch-worm extended posture: wheels at x = +-0.813 m, body 0.30 m lower, wheelbase 1.625 m."
    joints: [
      0.195, 1.739, -0.924, -0.442, 0.912, -1.467, 2.858, 0.000,  # FR
      -0.195, -1.739, 0.924, 0.442, -0.912, 1.467, -2.858, 0.000,  # RR
      0.195, 1.739, -0.924, -0.442, 0.912, -1.467, 2.858, 0.000,  # RL
      -0.195, -1.739, 0.924, 0.442, -0.912, 1.467, -2.858, 0.000]  # FL
  - name: SCULL_STANCE
    mode: SCULL
    description: "Scull crouch: body about 0.49 m lower, near the sled; rear limbs hold their own values."
    joints: [
      0.031, 2.140, -1.655, -1.421, 0.996, -1.744, 1.419, 0.000,  # FR
      -0.109, -2.097, 1.725, 1.326, -1.097, 1.836, -1.562, 0.000,  # RR
      0.109, 2.097, -1.725, -1.326, 1.097, -1.836, 1.562, 0.000,  # RL
      -0.031, -2.140, 1.655, 1.421, -0.996, 1.744, -1.419, 0.000]  # FL
  - name: HIGH_STANCE
    description: "Body raised above the home stance; the way to and from the walking stance."
    joints: [
      0.197, 1.178, -0.393, -1.178, 1.178, -0.393, 1.178, 0.000,  # FR
      -0.197, -1.178, 0.393, 1.178, -1.178, 0.393, -1.178, 0.000,  # RR
      0.197, 1.178, -0.393, -1.178, 1.178, -0.393, 1.178, 0.000,  # RL
      -0.197, -1.178, 0.393, 1.178, -1.178, 0.393, -1.178, 0.000]  # FL
  - name: WALK_STANCE
    mode: WALK
    description: "Statically stable crawl stance (nominal values, to be verified on the physics robot)."
    joints: [
      0.223, 1.335, -0.445, -1.335, 1.335, -0.445, 1.335, 0.000,  # FR
      -0.223, -1.335, 0.445, 1.335, -1.335, 0.445, -1.335, 0.000,  # RR
      0.223, 1.335, -0.445, -1.335, 1.335, -0.445, 1.335, 0.000,  # RL
      -0.223, -1.335, 0.445, 1.335, -1.335, 0.445, -1.335, 0.000]  # FL
primitives:
  - name: DRIVE_STEP
    kind: mobility
    mode: DRIVE
    from_posture: DRIVE_STANCE
    to_posture: DRIVE_STANCE
    distance_m: 0.1
    duration_s: 2.084
    energy_j: 3.08
    lower_bound_j_per_m: 30.8
    description: "Drive 0.1 m, limbs locked in the home stance, wheels at +-0.4 rad/s."
  - name: INCHWORM_STEP
    kind: mobility
    mode: INCHWORM
    from_posture: INCHWORM_STANCE
    to_posture: INCHWORM_STANCE
    distance_m: 0.2
    duration_s: 5.882
    energy_j: 528.0
    lower_bound_j_per_m: 2640.0
    description: "Inch-worm 0.2 m: contract with the front wheels held, extend with the rear wheels held."
  - name: SCULL_STEP
    kind: mobility
    mode: SCULL
    from_posture: SCULL_STANCE
    to_posture: SCULL_STANCE
    distance_m: 0.2
    duration_s: 10.0
    energy_j: 230.0
    lower_bound_j_per_m: 1150.0
    description: "Scull 0.2 m: limb sweeps from the crouch, wheels not spinning."
  - name: WALK_STEP
    kind: mobility
    mode: WALK
    from_posture: WALK_STANCE
    to_posture: WALK_STANCE
    distance_m: 0.1
    duration_s: 10.0
    energy_j: 923.0
    lower_bound_j_per_m: 9230.0
    description: "Walk 0.1 m: half a stride of the statically stable crawl."
  - name: UNSTOW
    kind: transition
    from_posture: STOWED
    to_posture: CROUCH
    duration_s: 12.0
    energy_j: 1240.0
    description: "Unfold the limbs and lift the body off the sled."
  - name: STOW
    kind: transition
    from_posture: CROUCH
    to_posture: STOWED
    duration_s: 12.0
    energy_j: 1380.0
    description: "Lower the body onto the sled and fold the limbs."
  - name: CROUCH_TO_DRIVE
    kind: transition
    from_posture: CROUCH
    to_posture: DRIVE_STANCE
    duration_s: 5.0
    energy_j: 694.0
    description: "Rise from the crouch to the home stance."
  - name: DRIVE_TO_CROUCH
    kind: transition
    from_posture: DRIVE_STANCE
    to_posture: CROUCH
    duration_s: 5.0
    energy_j: 525.0
    description: "Lower from the home stance to the crouch."
  - name: DRIVE_TO_INCHWORM
    kind: transition
    from_posture: DRIVE_STANCE
    to_posture: INCHWORM_STANCE
    duration_s: 8.0
    energy_j: 2190.0
    description: "Front limbs reach forward, rear limbs back (8.0 s from home)."
  - name: INCHWORM_TO_DRIVE
    kind: transition
    from_posture: INCHWORM_STANCE
    to_posture: DRIVE_STANCE
    duration_s: 8.0
    energy_j: 1620.0
    description: "Contract from the inch-worm extended posture to home."
  - name: DRIVE_TO_SCULL
    kind: transition
    from_posture: DRIVE_STANCE
    to_posture: SCULL_STANCE
    duration_s: 3.9
    energy_j: 434.0
    description: "Crouch from home to the scull stance (3.9 s), wheels still."
  - name: SCULL_TO_DRIVE
    kind: transition
    from_posture: SCULL_STANCE
    to_posture: DRIVE_STANCE
    duration_s: 3.9
    energy_j: 841.0
    description: "Rise from the scull crouch to home."
  - name: CROUCH_TO_SCULL
    kind: transition
    from_posture: CROUCH
    to_posture: SCULL_STANCE
    duration_s: 3.0
    energy_j: 434.0
    description: "Settle from the crouch into the scull stance."
  - name: SCULL_TO_CROUCH
    kind: transition
    from_posture: SCULL_STANCE
    to_posture: CROUCH
    duration_s: 3.0
    energy_j: 300.0
    description: "Lift from the scull stance to the crouch."
  - name: DRIVE_TO_HIGH
    kind: transition
    from_posture: DRIVE_STANCE
    to_posture: HIGH_STANCE
    duration_s: 6.0
    energy_j: 2260.0
    description: "Raise the body above the home stance."
  - name: HIGH_TO_DRIVE
    kind: transition
    from_posture: HIGH_STANCE
    to_posture: DRIVE_STANCE
    duration_s: 6.0
    energy_j: 1040.0
    description: "Lower the body back to the home stance."
  - name: HIGH_TO_WALK
    kind: transition
    from_posture: HIGH_STANCE
    to_posture: WALK_STANCE
    duration_s: 5.0
    energy_j: 284.0
    description: "Place the feet for the crawl."
  - name: WALK_TO_HIGH
    kind: transition
    from_posture: WALK_STANCE
    to_posture: HIGH_STANCE
    duration_s: 5.0
    energy_j: 293.0
    description: "Gather the feet from the crawl stance."
