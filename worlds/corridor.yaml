# yaml-language-server: $schema=./world.schema.json
#
# A straight corridor, 2 m wide and 20 m long: the corridor controller's home ground. The robot starts
# 1 m from the west end and drives 18 m east along the centre line.
# Units: metres, seconds; heading in degrees. See worlds/office.yaml for every key explained.

name: corridor
description: Straight corridor, 2 m wide (free space x -1..19, y -1..1), goal 18 m ahead.
resolution: 0.05            # m per grid cell
time_limit: 200             # s

start: {x: 0.0, y: 0.0, heading_deg: 0.0}   # m, m, degrees CCW from +x
goal: {x: 18.0, y: 0.0}                     # m, m

obstacles:                  # rect: [x0, y0, x1, y1] in m
  - rect: [-1.1, 1.0, 19.1, 1.1]      # north wall
  - rect: [-1.1, -1.1, 19.1, -1.0]    # south wall
  - rect: [-1.1, -1.1, -1.0, 1.1]     # west end
  - rect: [19.0, -1.1, 19.1, 1.1]     # east end

sonar:
  range_sigma: 0.015        # m: Gaussian range noise
  dropout: 0.03             # probability of a lost reading
