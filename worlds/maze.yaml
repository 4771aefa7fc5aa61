# yaml-language-server: $schema=./world.schema.json
#
# A maze of 5 x 4 cells, corridors 1.5 m wide between 0.25 m walls: one route, winding through
# every cell, from the south-west cell to the north-east one (24.4 m for the body against 8.6 m
# as the crow flies). Drawn as an ASCII map, one character per 0.25 m.
# Units: metres, seconds; heading in degrees. See worlds/office.yaml for every key explained.

name: maze
description: A 9 x 7.25 m maze, 1.5 m corridors, one winding route through all 20 cells.
resolution: 0.05            # m per grid cell
time_limit: 600             # s

start: {x: 1.0, y: 1.0, heading_deg: 0.0}   # the south-west cell
goal: {x: 8.0, y: 6.25}                     # the north-east cell (the default goal)
goals:                                      # --goal NAME (letter case ignored)
  exit: {x: 8.0, y: 6.25}
  centre: {x: 4.5, y: 4.5}                  # the middle cell of the third row
  south_east: {x: 8.0, y: 1.0}

map:
  origin: [0.0, 0.0]        # the lower-left corner of the last row (m)
  cell: 0.25                # m per character
  rows: |
    ####################################
    #...........................#......#
    #...........................#......#
    #...........................#......#
    #...........................#......#
    #...........................#......#
    #...........................#......#
    #......###############......#......#
    #......#.............#......#......#
    #......#.............#......#......#
    #......#.............#......#......#
    #......#.............#......#......#
    #......#.............#......#......#
    #......#.............#......#......#
    #......#......#......#......#......#
    #.............#......#......#......#
    #.............#......#......#......#
    #.............#......#......#......#
    #.............#......#......#......#
    #.............#......#......#......#
    #.............#......#......#......#
    ###############......#......#......#
    #....................#.............#
    #....................#.............#
    #....................#.............#
    #....................#.............#
    #....................#.............#
    #....................#.............#
    ####################################
