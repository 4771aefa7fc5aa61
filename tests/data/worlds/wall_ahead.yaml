# Wheel-stall test world (tests/test_run_*.py): a wall across a closed box 0.5 m ahead of the start,
# the goal behind it. The sonar never echoes (dropout 1: think of a sound-absorbing wall), so the
# controllers see free space, drive straight at the wall and the wheels stall against it.
# Units: metres, seconds; heading in degrees.

name: wall_ahead
description: Closed box with a wall 0.5 m ahead of the start and the goal behind it (stall test).
resolution: 0.05            # m per grid cell
time_limit: 20              # s

start: {x: 0.0, y: 0.0, heading_deg: 0.0}   # m, m, degrees CCW from +x
goal: {x: 1.5, y: 0.0}                      # m, m

obstacles:
  - rect: [0.5, -1.0, 0.6, 1.0]       # the wall ahead, across the whole box
  - rect: [-1.1, 1.0, 2.1, 1.1]       # north wall
  - rect: [-1.1, -1.1, 2.1, -1.0]     # south wall
  - rect: [-1.1, -1.1, -1.0, 1.1]     # west end
  - rect: [2.0, -1.1, 2.1, 1.1]       # east end

sonar:                      # every reading lost (reads max range, 5 m)
  range_sigma: 0.0
  dropout: 1.0
  specular_deg: 90.0
