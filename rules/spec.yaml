# yaml-language-server: $schema=./rulebase.schema.json
#
# The baseline as first written: the same rule base as rules/paper.yaml (the paper's Tables 1 and 2,
# DESIGN §4) with every controller and filter choice as DESIGN §5 and §6 first give them, before the measured
# departures recorded in docs/TUNING.md (q = 0.02, v_w = 0.25 m/s, obstacle avoidance on its own sonar
# and slowing on d_min, wall following at d_ref between two walls, no goal handover).
# Use it to see what each departure buys:
#   difnav compare --world worlds/office.yaml --fusion dif --seeds 20 --rules rules/spec.yaml
# Every key is explained in rules/paper.yaml.

description: >-  # one line for `difnav rules list`
  The same tables with every law as first written, before the departures (a baseline).

# Robot limits and body (DESIGN §2). Every key is optional: a missing key takes the default shown.
robot:
  v_max: 0.3            # m/s, > 0, at most 1.2 (the Pioneer's own top speed): navigation speed limit |v|
  w_max: 1.0            # rad/s, > 0, at most 5.24 (300 deg/s): navigation turn-rate limit |w|
  a_v: 0.3              # m/s^2, > 0: translational acceleration and deceleration limit
  a_w: 1.7453292519943295  # rad/s^2, > 0: rotational acceleration and deceleration limit (100 deg/s^2)
  radius: 0.25          # m, > 0: body radius for collision checks (the body is 0.511 m x 0.425 m)
  period: 0.1           # s, > 0: control cycle period T (the P2OS server information packet period)
  goal_tolerance: 0.1   # m, > 0: the goal is reached when the robot is closer than this

# Sonar ring (DESIGN §2, §3).
sonar:
  min_range: 0.1        # m, >= 0: shortest range a sonar reports
  max_range: 5.0        # m, > 0: "no echo" reads this; longer readings are clamped to it. It also fixes
                        #   the inputs' universes: [0, max_range] m and, for side_product, [0, max_range^2] m^2
  hold: 2               # samples, integer >= 1: each sonar's value is the least of its last N readings

# The fuzzy supervisor (DESIGN §4): three antecedents, five sets each, singleton consequents.
fuzzy:
  conjunction: product  # rule firing strength from its two memberships: product (the default) | min

  # Consequents (zero-order Takagi-Sugeno singletons): dimensionless covariances, each > 0, declared from
  # the most trusted to the least (strictly increasing, or `rules check` warns). The v-filter scales
  # them by v_max^2 and the w-filter by w_max^2.
  singletons:
    TS: 0.01            # too small: the controller is trusted
    S: 0.1              # small
    M: 1                # medium
    B: 10               # big
    TB: 100             # too big: the controller is distrusted

  # Antecedents. Each set: shape (triangle: points [a, b, c] | trapezoid: points [a, b, c, d]) and its
  # breakpoints in the input's unit, non-decreasing; membership 1 at b (triangle) or on [b, c]
  # (trapezoid), 0 outside (a, c) or (a, d). An open shoulder is written with c = d = .inf.
  # Every value of the universe must belong to some set (`rules check` names any gap).
  inputs:
    d_min:              # least frontal sonar reading (sonars 1..6, +-10/30/50 deg)
      unit: m           # m (distance, universe [0, max_range]) | m^2 (product, universe [0, max_range^2])
      sets:
        TS: {shape: trapezoid, points: [0.0, 0.0, 0.3, 0.6]}
        S:  {shape: triangle,  points: [0.3, 0.6, 1.0]}
        M:  {shape: triangle,  points: [0.6, 1.0, 1.5]}
        B:  {shape: triangle,  points: [1.0, 1.5, 2.2]}
        TB: {shape: trapezoid, points: [1.5, 2.2, .inf, .inf]}   # DESIGN §4's (1.5, 2.2, inf)
    side_product:       # d_l * d_r, product of the two side distances
      unit: m^2         # the same sets as the distances, breakpoints squared (DESIGN §4)
      sets:
        TS: {shape: trapezoid, points: [0.0, 0.0, 0.09, 0.36]}
        S:  {shape: triangle,  points: [0.09, 0.36, 1.0]}
        M:  {shape: triangle,  points: [0.36, 1.0, 2.25]}
        B:  {shape: triangle,  points: [1.0, 2.25, 4.84]}
        TB: {shape: trapezoid, points: [2.25, 4.84, .inf, .inf]}
    side_min:           # min(d_l, d_r), the nearer side
      unit: m
      sets:
        TS: {shape: trapezoid, points: [0.0, 0.0, 0.3, 0.6]}
        S:  {shape: triangle,  points: [0.3, 0.6, 1.0]}
        M:  {shape: triangle,  points: [0.6, 1.0, 1.5]}
        B:  {shape: triangle,  points: [1.0, 1.5, 2.2]}
        TB: {shape: trapezoid, points: [1.5, 2.2, .inf, .inf]}

  # Rule tables: IF <rows> is <row set> AND <columns> is <column set> THEN R_<output> is <cell>.
  #   rows / columns: input names (d_min, side_product, side_min)
  #   outputs: controller instance names (see controllers:), in the order of each cell's entries
  #   header: the column sets, left to right; grid: one line per row set, one cell per column.
  #   A cell names one singleton per output, joined by '/' (e.g. TB/TS/S reads R2/R3/R4).
  # Every row x column cell must be filled, with declared names only.
  tables:
    table_1:            # the paper's Table 1: corridor controller R1
      rows: d_min
      columns: side_product
      outputs: [corridor]
      header: [TS, S,  M,  B,  TB]
      grid:
        TS:   [TB, TB, TB, TB, TB]
        S:    [S,  M,  B,  TB, TB]
        M:    [TS, TS, TS, TB, TB]
        B:    [TS, TS, TS, TB, TB]
        TB:   [TS, TS, TS, TB, TB]
    table_2:            # the paper's Table 2: each cell reads R2/R3/R4
      rows: d_min
      columns: side_min
      outputs: [point_to_point, obstacle_avoidance, wall_following]
      header: [TS,       S,        M,        B,        TB]
      grid:
        TS:   [TB/TS/TB, TB/TS/TB, TB/TS/TB, TB/TS/TB, TB/TS/TB]
        S:    [TB/TS/S,  TB/TS/M,  TB/TS/B,  TB/TS/TB, TB/TS/TB]
        M:    [TB/TB/TS, TB/TB/TS, TB/TB/TS, TB/TB/TB, TB/TB/TB]
        B:    [TB/TB/TS, TB/TB/TS, B/TB/TS,  S/TB/TB,  TS/TB/TB]
        TB:   [TB/TB/TS, TB/TB/TS, B/TB/TS,  S/TB/TB,  TS/TB/TB]

# The four controllers (DESIGN §6): instance name -> {type: registered controller type, its parameters}.
# Canonical instance names: corridor, point_to_point, obstacle_avoidance, wall_following. Every
# controller named in a table needs a block here, and every block a table. Missing keys take defaults.
controllers:
  corridor:
    type: corridor      # corridor | point_to_point | obstacle_avoidance | wall_following
    v_c: 0.3            # m/s, > 0, at most robot.v_max: cruise speed, v = v_c cos(th~)
    k_th: 1.0           # 1/s, > 0: heading gain, w = -k_th tanh(th~) - ...
    k_x: 2.0            # 1/m^2, > 0: lateral-offset gain
    goal_radius: 0.0    # m, >= 0: closer than this to the goal, align with the line to the goal instead of the
                        #   corridor axis and drive to it; 0 = never (DESIGN §6 literal). docs/TUNING.md
  point_to_point:
    type: point_to_point
    k_rho: 3.0          # 1/m, > 0: distance gain, v = v_max tanh(k_rho rho) cos(alpha) (full speed to ~0.5 m)
    k_w: 1.0            # 1/s, > 0: bearing gain, alpha' = -k_w alpha
  obstacle_avoidance:
    type: obstacle_avoidance
    k_w: 1.0            # 1/s, > 0: turn gain toward the freest direction, w = k_w * direction
    d_slow: 0.6         # m, > 0: start slowing down below this frontal distance
    d_stop: 0.25        # m, >= 0, below d_slow: frontal distance at which v reaches 0
    range_cap: 2.0      # m, > 0: ranges are capped at this when scoring directions
    goal_bias: 0.5      # 1/rad, >= 0: score = min(range, range_cap) - goal_bias |direction - goal bearing|
    min_speed_factor: 0.2  # 1, 0..1: v is scaled by max(min_speed_factor, cos(direction))
    widen: 0            # sonars, integer 0..3, used with free_on range only: a direction is as free as the
                        #   least range over it and this many neighbouring front sonars each side (the body is
                        #   0.5 m wide); 0 = its own sonar only (DESIGN §6 literal: steered through a single free
                        #   beam at the box corner)
    slow_on: d_min      # direction | d_min: the distance that sets the speed, the chosen direction's freeness
                        #   (see free_on), or d_min (DESIGN §6 literal: stalls beside an obstacle not in the way)
    free_on: range       # range | path: how free a direction is, its widened sonar range (widen above), or the
                        #   body's free travel along it before it meets a front sonar's hit point (catches a
                        #   wall end at +-30 deg in the body's way, which a widened range misses). docs/TUNING.md
    path_margin: 0.05   # m, >= 0: free_on path takes the body as a disc of radius robot.radius + path_margin
    commit: false       # true | false: keep turning to the side chosen last while the front is blocked (d_min <
                        #   commit_clear) unless the other side scores commit_margin more; ends the +-10 deg stall.
                        #   Off here: the paper's law. rules/navigate.yaml turns it on
  wall_following:
    type: wall_following
    d_ref: 1.5          # m, > 0: distance held from the nearer wall (1.5 m hands over to point-to-point)
    v_w: 0.25            # m/s, > 0, at most robot.v_max: speed along the wall (the first-written 0.25 dragged the fused
                        #   speed to ~0.275 m/s in corridors, where wall following shares the trust). docs/TUNING.md
    k_th: 1.0           # 1/s, > 0: heading gain on tanh(th~)
    k_d: 2.0            # 1/m^2, > 0: distance-error gain
    between_walls: d_ref   # centre | d_ref: with a wall line on both sides, hold min(d_ref, half their spacing)
                        #   from the nearer (centre), or d_ref (DESIGN §6 literal; weaves in a corridor narrower
                        #   than 2 d_ref as the nearer side flips). docs/TUNING.md
    goal_radius: 0.0    # m, >= 0: closer than this to the goal, align with the line to the goal instead of the
                        #   wall and drive to it; 0 = never (DESIGN §6 literal: a goal 1 m from two walls is
                        #   circled at d_ref until the time limit). docs/TUNING.md

# Fusion of the four proposals (DESIGN §5): type is a registered strategy (dif, the paper's decentralised
# information filter, or an alternative of DESIGN §8); the other keys are that strategy's parameters.
fusion:
  type: dif
  q_v: 0.02              # v_max^2, > 0: process-noise variance of the v channel's random walk. DESIGN §5's 0.02
                        #   (q S = 2 with one TS and three TB: pole 0.27) leaves the all-TB case (pole 0.97,
                        #   ~3 s) coasting on a stale command; 1.0: poles 0.0098 (TS + 3 TB), 0.82 (all TB,
                        #   ~0.5 s). docs/TUNING.md
  q_w: 0.02              # w_max^2, > 0: process-noise variance of the w channel's random walk (as q_v)
  prior_information: 1.0e-6  # 1/v_max^2, > 0: initial information Y(0) of both channels
