# A tiny world for the live-session tests (tests/test_run_*.py): a 3 m corridor, 2 m wide, goal 1.5 m
# ahead of the start (about 6-7 s at 0.3 m/s). Noise-free sonar, so every run is the same.
# Units: metres, seconds; heading in degrees. See worlds/office.yaml for every key explained.

name: tiny
description: Straight corridor (free space x -1..2.5, y -1..1), goal 1.5 m ahead; ideal sonar.
resolution: 0.05            # m per grid cell
time_limit: 20              # s

start: {x: 0.0, y: 0.0, heading_deg: 0.0}   # m, m, degrees CCW from +x
goal: {x: 1.5, y: 0.0}                      # m, m

obstacles:
  - rect: [-1.1, 1.0, 2.6, 1.1]       # north wall
  - rect: [-1.1, -1.1, 2.6, -1.0]     # south wall
  - rect: [-1.1, -1.1, -1.0, 1.1]     # west end
  - rect: [2.5, -1.1, 2.6, 1.1]       # east end

sonar:                      # noise off: range_sigma 0 and dropout 0; specular 90 = never specular
  range_sigma: 0.0
  dropout: 0.0
  specular_deg: 90.0
