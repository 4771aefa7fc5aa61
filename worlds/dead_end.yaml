# yaml-language-server: $schema=./world.schema.json
#
# A dead end pointing at the goal: the robot starts in a 2.5 m corridor that runs straight east toward
# the goal and ends in a wall 2 m short of it. The goal room beyond is entered from a parallel corridor
# to the north, whose only link to the start corridor is at the west end, behind the robot. Following
# the straight line leads 8 m into the dead end; the route turns back, goes north and east, and enters
# the goal room by its 1.2 m door.
# Units: metres, seconds; heading in degrees. See worlds/office.yaml for every key explained.

name: dead_end
description: A corridor that dead-ends 2 m short of the goal; the way round is behind the start.
resolution: 0.05            # m per grid cell
time_limit: 400             # s

start: {x: 4.0, y: 1.25, heading_deg: 0.0}  # facing east, down the dead-end corridor
goal: {x: 14.0, y: 1.25}                    # the goal room, beyond the dead end (the default goal)
goals:                                      # --goal NAME (letter case ignored)
  goal_room: {x: 14.0, y: 1.25}
  dead_end: {x: 11.0, y: 1.25}              # the end of the start corridor
  north_east: {x: 15.0, y: 3.75}            # the far end of the north corridor

obstacles:
  # Outer walls (free space x 0..16, y 0..5)
  - rect: [-0.1, -0.1, 16.1, 0.0]
  - rect: [-0.1, 5.0, 16.1, 5.1]
  - rect: [-0.1, -0.1, 0.0, 5.1]
  - rect: [16.0, -0.1, 16.1, 5.1]
  # The wall between the two corridors, y 2.45..2.55: open x 0..2 (the link), a door x 13.0..14.2
  - rect: [2.0, 2.45, 13.0, 2.55]
  - rect: [14.2, 2.45, 16.0, 2.55]
  # The dead end: the start corridor's east wall, x 11.95..12.05 (the goal room lies beyond it)
  - rect: [11.95, 0.0, 12.05, 2.45]
