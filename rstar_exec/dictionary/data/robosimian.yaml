# The RoboSimian command dictionary (rstar-exec).
#
# The closed list of what ground may command and what the executive may report. Every
# numeric argument states both bounds; nominal costs, speeds and durations of motion are
# NOT here: their one home is the feasibility graph's primitives
# (rstar_exec/feasibility_graph/data/robosimian.yaml).
# Opcodes: 0x01xx mobility, 0x02xx posture, 0x03xx R*, 0x04xx system, 0x05xx manual.
name: robosimian
version: 1
description: >-
  Wheel-on-limb RoboSimian-style rover with four mobility modes (drive, inch-worm,
  scull, walk) and the R* on-board mode selector of seed 002.

constants:
  xi_min_m: 0.005              # docs/algorithms.md: C = energy / max(xi, xi_min)
  no_progress_distance_m: 0.05 # fault: less than this gained over no_progress_time_s
  no_progress_time_s: 120.0
  sol_energy_budget_j: 100000.0 # default sol budgets when a sequence states none (README)
  sol_duration_budget_s: 14400.0
  alpha: 0.1                   # eq. 11 step size
  delta: 5000.0                # eq. 10 dead-band, J/m (README, dictionary: why)
  lam: 750.0                   # eq. 15 latching strength, J/m
  rho: 0.05                    # eq. 19 lower-bound learning rate
  max_sequence_commands: 15000  # the YAML door's 150,000-node cap holds ~17,000 commands
  max_sol_unit_steps: 200000   # nominal unit steps of one sol (~116 h of driving)
  max_sol_output_bytes: 1000000000 # worst-case telemetry + events of one sol (1 GB)

commands:
  TRAVERSE:
    opcode: 0x0101
    category: mobility
    description: >-
      Travel distance_m with mode as the reference action a' of R* (seed 002, Alg. 1):
      the executive goes to the mode's posture, then lets R* deviate only when the
      measured J/m is off-nominal, and return afterwards.
    args:
      distance_m: {type: float, min: 0.01, max: 100.0, units: m,
                   description: distance goal along the heading}
      mode: {type: enum, values: [DRIVE, INCHWORM, SCULL, WALK],
             description: reference mobility mode}

  SET_DISTANCE_GOAL:
    opcode: 0x0501
    category: manual
    description: >-
      Manual operation (no on-board decisions): travel exactly distance_m in mode and
      nothing else. Seed 002 section 4: without R*, about 16 such commands per metre.
    args:
      mode: {type: enum, values: [DRIVE, INCHWORM, SCULL, WALK]}
      distance_m: {type: float, min: 0.01, max: 100.0, units: m}

  SET_ARTICULATION:
    opcode: 0x0502
    category: manual
    description: Turn active limb articulation on or off (manual operation).
    args:
      enabled: {type: bool}

  SET_CONTROLLER_GAINS:
    opcode: 0x0503
    category: manual
    description: Set the joint controller gains used while moving in mode.
    args:
      mode: {type: enum, values: [DRIVE, INCHWORM, SCULL, WALK]}
      kp: {type: float, min: 0.0, max: 2000.0, units: N.m/rad}
      kd: {type: float, min: 0.0, max: 200.0, units: N.m.s/rad}

  GOTO_POSTURE:
    opcode: 0x0201
    category: posture
    description: Move to a verified posture along the feasibility graph's transitions.
    args:
      posture:
        type: enum
        values: [STOWED, CROUCH, HIGH_STANCE, DRIVE_STANCE, INCHWORM_STANCE, SCULL_STANCE,
                 WALK_STANCE]

  RSTAR_SET_PARAMS:
    opcode: 0x0301
    category: rstar
    description: Change R*'s parameters for the following TRAVERSE commands.
    args:
      # Flight rule tighter than eq. 11's 0 < alpha <= 1: above 0.5, q(a') of a latched
      # reference under in-band costs decays to exactly 0 in floating point (at 1, in one
      # step), ties the modes at 0 and releases the latch with no off-nominal cost at all.
      alpha: {type: float, min: 0.001, max: 0.5, required: false,
              description: step size (eq. 11); at most 0.5 so that in-band costs keep the latch}
      delta: {type: float, min: 0.01, max: 100000.0, units: J/m, required: false,
              description: dead-band (eq. 10)}
      lambda: {type: float, min: 0.01, max: 100000.0, required: false,
               description: latching strength (eq. 15)}
      rho: {type: float, min: 0.001, max: 0.999, required: false,
            description: lower-bound learning rate (eq. 19)}

  RSTAR_SET_LOWER_BOUND:
    opcode: 0x0302
    category: rstar
    description: Set R*'s lower bound on the cost of one mode (C-bar of eq. 19).
    args:
      mode: {type: enum, values: [DRIVE, INCHWORM, SCULL, WALK]}
      value_j_per_m: {type: float, min: 0.1, max: 1000000.0, units: J/m}

  RSTAR_RESET_BOUNDS:
    opcode: 0x0303
    category: rstar
    description: Reset every lower bound to the feasibility graph's ground-verified figure.
    hazardous: true
    hazard_reason: discards the lower bounds learned on earlier sols

  SELECTOR_SET:
    opcode: 0x0304
    category: rstar
    description: >-
      Choose who picks the mode at each TRAVERSE unit step: RSTAR (seed 002, measured J/m;
      the default), LEARNED (a seed 000 model product, gated by P(Q > 0)) or GUARDED (R*
      inside the modes the model permits). No permitted mode: halt in place, call the
      operator (exit 5). product names a model file in the products folder, model_sha256
      pins its envelope sha256; checked by rstar validate and again on board
      (docs/executive.md).
    args:
      selector: {type: enum, values: [RSTAR, LEARNED, GUARDED]}
      product: {type: string, max_length: 255, required: false, default: "",
                description: model file name inside the products folder (LEARNED and GUARDED)}
      model_sha256: {type: string, max_length: 64, required: false, default: "",
                     description: the model file's envelope sha256 (64 lowercase hex digits)}

  WAIT:
    opcode: 0x0401
    category: system
    description: Hold still for duration_s.
    args:
      duration_s: {type: float, min: 0.0, max: 86400.0, units: s}

  STOP:
    opcode: 0x0402
    category: system
    description: End the sequence here; the robot holds its posture.

  DOWNLINK:
    opcode: 0x0403
    category: system
    description: Queue a data product for the next downlink pass.
    args:
      product: {type: enum, values: [SUMMARY, EVENTS, TELEMETRY, ALL, DEM], required: false,
                default: SUMMARY}
      priority: {type: int, min: 1, max: 9, required: false, default: 5}
      label: {type: string, max_length: 80, required: false, default: ""}

  IMU_CALIBRATE:
    opcode: 0x0404
    category: system
    description: Calibrate the IMU while resting on the belly sled.
    args:
      duration_s: {type: float, min: 1.0, max: 600.0, units: s}
    preconditions:
      - {posture: STOWED, description: the body must rest still on the sled}

  FAULT_PROTECTION:
    opcode: 0x0405
    category: system
    description: Enable or disable the no-progress fault response.
    args:
      enabled: {type: bool}
    hazardous: true
    hazard_reason: with it off a stalled traverse keeps spending energy until its goal

events:
  SEQUENCE_STARTED:    {id: 0x0001, severity: ACTIVITY_HI,
                        format: "sequence {sequence} started (sol {sol}, {commands} commands)"}
  CMD_DISPATCHED:      {id: 0x0002, severity: COMMAND,
                        format: "command {command} {cmd} dispatched (line {line})"}
  CMD_COMPLETED:       {id: 0x0003, severity: COMMAND,
                        format: "command {command} {cmd} completed at odometer {odometer_m:.3f} m"}
  CMD_FAILED:          {id: 0x0004, severity: WARNING_HI,
                        format: "command {command} {cmd} failed: {reason}"}
  MODE_SWITCH:         {id: 0x0010, severity: ACTIVITY_HI,
                        format: "mode {from_mode} -> {to_mode} at odometer {odometer_m:.3f} m ({traverse_m:.3f} m into the command)"}
  LATCH_RELEASE:       {id: 0x0011, severity: ACTIVITY_HI,
                        format: "reference mode {mode} released at odometer {odometer_m:.3f} m"}
  RETURN_TO_REFERENCE: {id: 0x0012, severity: ACTIVITY_HI,
                        format: "returned to reference mode {mode} at odometer {odometer_m:.3f} m"}
  LOWER_BOUND_UPDATE:  {id: 0x0013, severity: ACTIVITY_LO,
                        format: "lower bound of {mode}: {old:.3f} -> {new:.3f} J/m"}
  POSTURE_REACHED:     {id: 0x0020, severity: ACTIVITY_LO,
                        format: "posture {posture} reached"}
  FAULT:               {id: 0x0030, severity: WARNING_HI, format: "fault {code}: {detail}"}
  SAFE_STOP:           {id: 0x0031, severity: FATAL,
                        format: "safe stop in posture {posture}: {reason}"}
  SEQUENCE_COMPLETE:   {id: 0x0005, severity: ACTIVITY_HI,
                        format: "sequence {sequence} complete: odometer {odometer_m:.3f} m, {energy_j:.1f} J"}
  STATE_LOADED:        {id: 0x0040, severity: ACTIVITY_LO,
                        format: "on-board state loaded from {path}"}
  STATE_REFUSED:       {id: 0x0041, severity: WARNING_LO,
                        format: "on-board state {path} refused: {reason}; cold start"}
  RESUMED:             {id: 0x0042, severity: ACTIVITY_HI,
                        format: "resumed at command {command}"}
  PARAMS_SET:          {id: 0x0050, severity: ACTIVITY_LO,
                        format: "R* parameters set: {params}"}
  SELECTOR_SET:        {id: 0x0051, severity: ACTIVITY_HI,
                        format: "mode selector {selector} active (product {product})"}
  OPERATOR_CALL:       {id: 0x0032, severity: WARNING_HI,
                        format: "operator call: the terrain model permits no mode at odometer {odometer_m:.3f} m; halted in {posture}, brakes on"}
  DOWNLINK:            {id: 0x0060, severity: ACTIVITY_LO,
                        format: "downlink queued: {product} (priority {priority})"}

telemetry:
  time_s:         {type: float, units: s, min: 0.0, description: time since sequence start}
  odometer_m:     {type: float, units: m, description: "sol odometer: distance travelled along the heading since the sol started"}
  energy_j:       {type: float, units: J, min: 0.0, description: energy spent so far}
  mode:           {type: enum, values: [DRIVE, INCHWORM, SCULL, WALK]}
  posture:        {type: string}
  cost_j_per_m:   {type: float, units: J/m, description: measured cost of the last step}
  q_DRIVE:        {type: float, description: R* action value of DRIVE}
  q_INCHWORM:     {type: float, description: R* action value of INCHWORM}
  q_SCULL:        {type: float, description: R* action value of SCULL}
  q_WALK:         {type: float, description: R* action value of WALK}
  qm_DRIVE:       {type: float, description: "terrain model's mean Q of DRIVE (LEARNED, GUARDED)"}
  qm_INCHWORM:    {type: float, description: "terrain model's mean Q of INCHWORM (LEARNED, GUARDED)"}
  qm_SCULL:       {type: float, description: "terrain model's mean Q of SCULL (LEARNED, GUARDED)"}
  qm_WALK:        {type: float, description: "terrain model's mean Q of WALK (LEARNED, GUARDED)"}
  qp_DRIVE:       {type: float, min: 0.0, max: 1.0, description: "P(Q > 0) of DRIVE, the gate's figure (LEARNED, GUARDED)"}
  qp_INCHWORM:    {type: float, min: 0.0, max: 1.0, description: "P(Q > 0) of INCHWORM (LEARNED, GUARDED)"}
  qp_SCULL:       {type: float, min: 0.0, max: 1.0, description: "P(Q > 0) of SCULL (LEARNED, GUARDED)"}
  qp_WALK:        {type: float, min: 0.0, max: 1.0, description: "P(Q > 0) of WALK (LEARNED, GUARDED)"}
  lb_DRIVE:       {type: float, units: J/m, min: 0.0, description: R* lower bound of DRIVE}
  lb_INCHWORM:    {type: float, units: J/m, min: 0.0, description: R* lower bound of INCHWORM}
  lb_SCULL:       {type: float, units: J/m, min: 0.0, description: R* lower bound of SCULL}
  lb_WALK:        {type: float, units: J/m, min: 0.0, description: R* lower bound of WALK}
  # per-step summaries of the PyBullet robot's senses (sim/observation.py): mean and max
  # over the 10 Hz trace of one primitive; empty for a plant that cannot see
  obs_pitch_rad_mean:
    {type: float, units: rad, description: "body pitch nose up (IMU); mean over the step"}
  obs_pitch_rad_max:
    {type: float, units: rad, description: "body pitch nose up (IMU); max over the step"}
  obs_roll_rad_mean:
    {type: float, units: rad, description: "body roll left up (IMU); mean over the step"}
  obs_roll_rad_max:
    {type: float, units: rad, description: "body roll left up (IMU); max over the step"}
  obs_speed_cmd_mps_mean:
    {type: float, units: m/s, min: 0.0, description: "commanded speed; mean over the step"}
  obs_speed_cmd_mps_max:
    {type: float, units: m/s, min: 0.0, description: "commanded speed; max over the step"}
  obs_speed_mps_mean:
    {type: float, units: m/s, description: "body speed along its heading; mean over the step"}
  obs_speed_mps_max:
    {type: float, units: m/s, description: "body speed along its heading; max over the step"}
  obs_lateral_speed_mps_mean:
    {type: float, units: m/s, description: "body speed to its left; mean over the step"}
  obs_lateral_speed_mps_max:
    {type: float, units: m/s, description: "body speed to its left; max over the step"}
  obs_vertical_speed_mps_mean:
    {type: float, units: m/s, description: "body speed up; mean over the step"}
  obs_vertical_speed_mps_max:
    {type: float, units: m/s, description: "body speed up; max over the step"}
  obs_body_height_m_mean:
    {type: float, units: m, description: "body centre above the ground under it; mean over the step"}
  obs_body_height_m_max:
    {type: float, units: m, description: "body centre above the ground under it; max over the step"}
  obs_limb_torque_nm_mean_FR:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of limb FR joints 1-7; mean over the step"}
  obs_limb_torque_nm_max_FR:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of limb FR joints 1-7; max over the step"}
  obs_limb_torque_nm_mean_RR:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of limb RR joints 1-7; mean over the step"}
  obs_limb_torque_nm_max_RR:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of limb RR joints 1-7; max over the step"}
  obs_limb_torque_nm_mean_RL:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of limb RL joints 1-7; mean over the step"}
  obs_limb_torque_nm_max_RL:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of limb RL joints 1-7; max over the step"}
  obs_limb_torque_nm_mean_FL:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of limb FL joints 1-7; mean over the step"}
  obs_limb_torque_nm_max_FL:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of limb FL joints 1-7; max over the step"}
  obs_wheel_torque_nm_mean_FR:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of wheel FR; mean over the step"}
  obs_wheel_torque_nm_max_FR:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of wheel FR; max over the step"}
  obs_wheel_torque_nm_mean_RR:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of wheel RR; mean over the step"}
  obs_wheel_torque_nm_max_RR:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of wheel RR; max over the step"}
  obs_wheel_torque_nm_mean_RL:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of wheel RL; mean over the step"}
  obs_wheel_torque_nm_max_RL:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of wheel RL; max over the step"}
  obs_wheel_torque_nm_mean_FL:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of wheel FL; mean over the step"}
  obs_wheel_torque_nm_max_FL:
    {type: float, units: N m, min: 0.0, description: "torque magnitude of wheel FL; max over the step"}
  obs_time_in_mode_s: {type: float, units: s, min: 0.0, description: time in the current mode}
  obs_dem_coverage:
    {type: float, min: 0.0, max: 1.0, description: "fraction of DEM cells seen after the step"}
