# yaml-language-server: $schema=./world.schema.json
#
# A room whose only door faces away from the goal: the robot starts inside a 4 x 4 m room in a hall,
# facing the goal, which lies beyond the room's east wall. The 1 m door is in the west wall, so the way
# out starts by turning its back on the goal. A reactive controller is pulled against the east wall
# and circles in the room (issue 10 measured 0/30); a route on the map leaves by the door and goes
# round the room. Walls 0.1 m thick, like office partitions.
# Units: metres, seconds; heading in degrees. See worlds/office.yaml for every key explained.

name: door_room
description: A 4 x 4 m room in a 12 x 8 m hall, its 1 m door facing away from the goal.
resolution: 0.05            # m per grid cell
time_limit: 300             # s

start: {x: 4.5, y: 4.0, heading_deg: 0.0}   # inside the room, facing the goal
goal: {x: 10.0, y: 4.0}                     # the hall, east of the room (the default goal)
goals:                                      # --goal NAME (letter case ignored)
  east: {x: 10.0, y: 4.0}                   # the default goal again, by name
  north_east: {x: 10.5, y: 7.0}             # the hall's far corner
  outside_door: {x: 1.0, y: 4.0}            # just outside the door
  south: {x: 4.0, y: 1.0}                   # the strip between the room and the hall's south wall

obstacles:
  # Hall walls (free space x 0..12, y 0..8)
  - rect: [-0.1, -0.1, 12.1, 0.0]     # south
  - rect: [-0.1, 8.0, 12.1, 8.1]      # north
  - rect: [-0.1, -0.1, 0.0, 8.1]      # west
  - rect: [12.0, -0.1, 12.1, 8.1]     # east
  # The room (free space x 2.1..5.9, y 2.1..5.9): its door is the gap y 3.5..4.5 in the west wall
  - rect: [2.0, 2.0, 6.0, 2.1]        # south wall
  - rect: [2.0, 5.9, 6.0, 6.0]        # north wall
  - rect: [5.9, 2.0, 6.0, 6.0]        # east wall (between the robot and the goal)
  - rect: [2.0, 2.0, 2.1, 3.5]        # west wall, south of the door
  - rect: [2.0, 4.5, 2.1, 6.0]        # west wall, north of the door
