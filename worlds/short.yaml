# yaml-language-server: $schema=./world.schema.json
#
# A tiny world for quick end-to-end tests: a 6 m corridor, 2 m wide, goal 4 m ahead of the start
# (about 15-20 s at 0.3 m/s). Noise-free sonar, so a run is the same on every seed.
# Units: metres, seconds; heading in degrees. See worlds/office.yaml for every key explained.

name: short
description: Short straight corridor (free space x -1..5, y -1..1) for quick tests; ideal sonar.
resolution: 0.05            # m per grid cell
time_limit: 40              # s

start: {x: 0.0, y: 0.0, heading_deg: 0.0}   # m, m, degrees CCW from +x
goal: {x: 4.0, y: 0.0}                      # m, m

obstacles:
  - rect: [-1.1, 1.0, 5.1, 1.1]       # north wall
  - rect: [-1.1, -1.1, 5.1, -1.0]     # south wall
  - rect: [-1.1, -1.1, -1.0, 1.1]     # west end
  - rect: [5.0, -1.1, 5.1, 1.1]       # east end

sonar:                      # noise off: range_sigma 0 and dropout 0; specular 90 = never specular
  range_sigma: 0.0
  dropout: 0.0
  specular_deg: 90.0
