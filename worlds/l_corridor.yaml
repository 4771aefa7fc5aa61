# yaml-language-server: $schema=./world.schema.json
#
# An L-shaped corridor, 2 m wide, drawn as an ASCII map: 10 m east, then a left turn and 10 m north.
# Exercises corridor centring, the outer wall at the end of the first leg and the turn.
# Units: metres, seconds; heading in degrees. See worlds/office.yaml for every key explained.

name: l_corridor
description: L-shaped corridor (ASCII map, 0.5 m characters), 2 m wide, left turn at x = 9 m.
resolution: 0.05            # m per grid cell
time_limit: 200             # s

start: {x: 0.0, y: 0.0, heading_deg: 0.0}   # m, m, degrees CCW from +x
goal: {x: 9.0, y: 9.0}                      # m, m

# ASCII map: '#' is an obstacle cell, '.' (or a space) is free. The top text row is the northmost.
map:
  origin: [-1.5, -1.5]      # m: world position of the lower-left corner of the LAST (southmost) row
  cell: 0.5                 # m per character, > 0 (here a 0.5 m thick wall is one '#')
  rows: |
    ..................######.
    ..................#....#.
    ..................#....#.
    ..................#....#.
    ..................#....#.
    ..................#....#.
    ..................#....#.
    ..................#....#.
    ..................#....#.
    ..................#....#.
    ..................#....#.
    ..................#....#.
    ..................#....#.
    ..................#....#.
    ..................#....#.
    ..................#....#.
    ..................#....#.
    ..................#....#.
    ###################....#.
    #......................#.
    #......................#.
    #......................#.
    #......................#.
    ########################.

# Free space: x -1..10, y -1..1 (first leg) and x 8..10, y -1..10 (second leg).
# Sonar and odometry take their defaults (see worlds/office.yaml): realistic noise, no odometry drift.
