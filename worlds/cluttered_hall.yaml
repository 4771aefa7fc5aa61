# yaml-language-server: $schema=./world.schema.json
#
# A cluttered hall: a 14 x 10 m hall (a canteen or an open-plan office) with tables, cabinets, pillars
# and bins scattered across it. The gaps between them are 0.8 m to 2 m wide, and no straight line
# from the start to a goal is free: the robot threads its way between the furniture.
# Units: metres, seconds; heading in degrees. See worlds/office.yaml for every key explained.

name: cluttered_hall
description: A 14 x 10 m hall with tables, cabinets, pillars and bins scattered across it.
resolution: 0.05            # m per grid cell
time_limit: 300             # s

start: {x: 1.0, y: 5.0, heading_deg: 0.0}   # the hall's west side
goal: {x: 13.0, y: 5.0}                     # the east side (the default goal)
goals:                                      # --goal NAME (letter case ignored)
  east: {x: 13.0, y: 5.0}
  north_east: {x: 13.0, y: 9.0}
  south_east: {x: 13.0, y: 1.0}
  middle: {x: 7.0, y: 3.2}

obstacles:
  # Hall walls (free space x 0..14, y 0..10)
  - rect: [-0.1, -0.1, 14.1, 0.0]
  - rect: [-0.1, 10.0, 14.1, 10.1]
  - rect: [-0.1, -0.1, 0.0, 10.1]
  - rect: [14.0, -0.1, 14.1, 10.1]
  # Structural pillars, 0.4 m square, on a 4 m grid
  - rect: [3.8, 1.8, 4.2, 2.2]
  - rect: [3.8, 7.8, 4.2, 8.2]
  - rect: [9.8, 1.8, 10.2, 2.2]
  - rect: [9.8, 7.8, 10.2, 8.2]
  # Tables (1.6 x 0.8 m) in an irregular layout
  - rect: [2.4, 4.4, 3.2, 6.0]        # across the straight line from the start
  - rect: [5.0, 3.8, 6.6, 4.6]
  - rect: [5.2, 5.8, 6.8, 6.6]
  - rect: [7.6, 4.2, 8.4, 5.8]
  - rect: [9.4, 5.4, 11.0, 6.2]
  - rect: [10.6, 3.4, 12.2, 4.2]
  - rect: [6.0, 8.2, 7.6, 9.0]
  - rect: [6.4, 1.0, 8.0, 1.8]
  # Cabinets against the walls
  - rect: [0.0, 8.6, 1.6, 10.0]
  - rect: [12.4, 0.0, 14.0, 0.5]
  - rect: [12.6, 6.6, 14.0, 7.2]
  # Bins and chairs (discs)
  - circle: [4.6, 5.2, 0.25]
  - circle: [12.0, 5.0, 0.3]
  - circle: [8.9, 2.8, 0.25]
  - circle: [3.0, 2.8, 0.25]
  - circle: [11.6, 8.8, 0.3]
