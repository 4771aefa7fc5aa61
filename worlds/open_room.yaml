# yaml-language-server: $schema=./world.schema.json
#
# An open room, 12 m x 10 m, with scattered obstacles between the start (south-west corner) and the
# goal (north-east corner): obstacle avoidance and point-to-point take turns.
# Units: metres, seconds; heading in degrees. See worlds/office.yaml for every key explained.

name: open_room
description: 12 m x 10 m room with pillars, boxes and a low wall scattered between start and goal.
resolution: 0.05            # m per grid cell
time_limit: 200             # s

start: {x: 1.0, y: 1.0, heading_deg: 45.0}  # m, m, degrees CCW from +x (facing the goal)
goal: {x: 11.0, y: 9.0}                     # m, m

obstacles:
  # Room walls (free space x 0..12, y 0..10)
  - rect: [-0.1, -0.1, 12.1, 0.0]
  - rect: [-0.1, 10.0, 12.1, 10.1]
  - rect: [-0.1, -0.1, 0.0, 10.1]
  - rect: [12.0, -0.1, 12.1, 10.1]
  # Furniture
  - circle: [3.5, 3.0, 0.4]           # pillar: centre x, y and radius (m)
  - circle: [6.0, 5.5, 0.5]
  - circle: [9.0, 7.0, 0.35]
  - rect: [4.5, 1.5, 5.5, 2.3]        # box
  - rect: [7.5, 3.0, 8.3, 4.2]        # box
  - rect: [2.0, 6.5, 3.2, 7.3]        # box, off the direct line
  - segment: [5.0, 8.0, 7.5, 7.0]     # a low wall at an angle: end points (m)
    thickness: 0.1                    # m, > 0 (default 0.1)
