# yaml-language-server: $schema=./world.schema.json
#
# Corridors 2 m wide meeting at three T junctions: the main corridor runs east from the start; at
# x = 8 a branch leads north to a cross corridor (a T at each end of the branch); at x = 13 a branch
# leads south. The goals are at the ends of the arms, none in line of sight of the start.
# Units: metres, seconds; heading in degrees. See worlds/office.yaml for every key explained.

name: t_junctions
description: 2 m corridors with three T junctions; goals at the arms' ends.
resolution: 0.05            # m per grid cell
time_limit: 400             # s

start: {x: 1.0, y: 0.0, heading_deg: 0.0}   # the main corridor's west end
goal: {x: 13.0, y: 10.0}                    # the cross corridor's east end (the default goal)
goals:                                      # --goal NAME (letter case ignored)
  north_west: {x: 3.0, y: 10.0}
  north_east: {x: 13.0, y: 10.0}
  south: {x: 13.0, y: -6.0}
  east: {x: 15.0, y: 0.0}

obstacles:
  # Main corridor (free space x 0..16, y -1..1)
  - rect: [-0.1, -1.1, 0.0, 1.1]      # west end
  - rect: [16.0, -1.1, 16.1, 1.1]     # east end
  - rect: [-0.1, 1.0, 7.0, 1.1]       # north wall, west of the north branch
  - rect: [9.0, 1.0, 16.1, 1.1]       # north wall, east of it
  - rect: [-0.1, -1.1, 12.0, -1.0]    # south wall, west of the south branch
  - rect: [14.0, -1.1, 16.1, -1.0]    # south wall, east of it
  # North branch (free space x 7..9, y 1..9)
  - rect: [6.9, 1.0, 7.0, 9.0]
  - rect: [9.0, 1.0, 9.1, 9.0]
  # Cross corridor (free space x 2..14, y 9..11)
  - rect: [1.9, 8.9, 7.0, 9.0]        # south wall, west of the branch
  - rect: [9.0, 8.9, 14.1, 9.0]       # south wall, east of it
  - rect: [1.9, 11.0, 14.1, 11.1]     # north wall
  - rect: [1.9, 8.9, 2.0, 11.1]       # west end
  - rect: [14.0, 8.9, 14.1, 11.1]     # east end
  # South branch (free space x 12..14, y -7..-1)
  - rect: [11.9, -7.1, 12.0, -1.0]
  - rect: [14.0, -7.1, 14.1, -1.0]
  - rect: [11.9, -7.1, 14.1, -7.0]    # its end
