# yaml-language-server: $schema=./world.schema.json
#
# A U-shaped trap in an open hall, its mouth facing the start, right on the start-goal line. A purely
# reactive controller drives into the U, meets the back wall, turns away, and is pulled back in by the
# goal: this is the classic local-minimum trap, and the fusion architecture has no planner to escape
# it. Expect timeouts here; it is shipped to show the limit, not tuned away.
# Units: metres, seconds; heading in degrees. See worlds/office.yaml for every key explained.

name: u_trap
description: U-shaped trap (3 m wide, 2.5 m deep) facing the start, on the start-goal line.
resolution: 0.05            # m per grid cell
time_limit: 240             # s

start: {x: 0.0, y: 0.0, heading_deg: 0.0}   # m, m, degrees CCW from +x
goal: {x: 10.0, y: 0.0}                     # m, m

obstacles:
  # Hall walls (free space x -2..13, y -6..6)
  - rect: [-2.1, -6.1, 13.1, -6.0]
  - rect: [-2.1, 6.0, 13.1, 6.1]
  - rect: [-2.1, -6.1, -2.0, 6.1]
  - rect: [13.0, -6.1, 13.1, 6.1]
  # The U: back wall at x = 6.5, arms reaching back toward the start to x = 4
  - rect: [6.5, -1.6, 6.7, 1.6]       # back wall
  - rect: [4.0, 1.4, 6.7, 1.6]        # north arm
  - rect: [4.0, -1.6, 6.7, -1.4]      # south arm
