# yaml-language-server: $schema=./world.schema.json
#
# An office floor: a 2 m corridor along the building with offices on both sides, each reached by a 1 m
# door in the corridor wall. The doors are not centred on the rooms and do not face each other, so a
# route from one office to another turns twice through narrow doors. The robot starts in office s1
# (south-west); the default goal is office n3 across the corridor.
# Units: metres, seconds; heading in degrees. See worlds/office.yaml for every key explained.

name: rooms
description: A 20 x 10 m office floor, a 2 m corridor with offices either side behind 1 m doors.
resolution: 0.05            # m per grid cell
time_limit: 400             # s

start: {x: 2.0, y: 2.0, heading_deg: 90.0}  # office s1, facing the corridor
goal: {x: 10.0, y: 8.0}                     # office n3 (the default goal)
goals:                                      # --goal NAME (letter case ignored)
  n1: {x: 2.0, y: 8.0}
  n3: {x: 10.0, y: 8.0}
  n5: {x: 18.0, y: 8.0}
  s2: {x: 6.0, y: 2.0}
  lab: {x: 12.0, y: 2.8}                    # the 8 m wide lab, south side, two doors
  corridor_east: {x: 19.0, y: 5.0}

obstacles:
  # Outer walls (free space x 0..20, y 0..10)
  - rect: [-0.1, -0.1, 20.1, 0.0]
  - rect: [-0.1, 10.0, 20.1, 10.1]
  - rect: [-0.1, -0.1, 0.0, 10.1]
  - rect: [20.0, -0.1, 20.1, 10.1]
  # South corridor wall, y 3.9..4.0; doors (gaps): s1 2.8..3.8, s2 6.5..7.5, lab 9.0..10.0 and 14.5..15.5, s4 16.5..17.5
  - rect: [0.0, 3.9, 2.8, 4.0]
  - rect: [3.8, 3.9, 6.5, 4.0]
  - rect: [7.5, 3.9, 9.0, 4.0]
  - rect: [10.0, 3.9, 14.5, 4.0]
  - rect: [15.5, 3.9, 16.5, 4.0]
  - rect: [17.5, 3.9, 20.0, 4.0]
  # North corridor wall, y 6.0..6.1; doors: n1 2.5..3.5, n2 4.5..5.5, n3 10.5..11.5, n4 12.5..13.5, n5 18.0..19.0
  - rect: [0.0, 6.0, 2.5, 6.1]
  - rect: [3.5, 6.0, 4.5, 6.1]
  - rect: [5.5, 6.0, 10.5, 6.1]
  - rect: [11.5, 6.0, 12.5, 6.1]
  - rect: [13.5, 6.0, 18.0, 6.1]
  - rect: [19.0, 6.0, 20.0, 6.1]
  # Partitions between the north offices (n1 0..4, n2 4..8, n3 8..12, n4 12..16, n5 16..20)
  - rect: [3.95, 6.1, 4.05, 10.0]
  - rect: [7.95, 6.1, 8.05, 10.0]
  - rect: [11.95, 6.1, 12.05, 10.0]
  - rect: [15.95, 6.1, 16.05, 10.0]
  # Partitions between the south offices (s1 0..4, s2 4..8, lab 8..16, s4 16..20)
  - rect: [3.95, 0.0, 4.05, 3.9]
  - rect: [7.95, 0.0, 8.05, 3.9]
  - rect: [15.95, 0.0, 16.05, 3.9]
  # Furniture: a desk in office n3 beside its door, a bench in the lab
  - rect: [8.3, 6.6, 9.5, 7.2]
  - rect: [11.0, 1.4, 13.0, 2.0]
