name: overhang
description: A gantry beam 3.2 m above the road and an overhanging branch at 2.6 m; the vehicle passes under both.
seed: 1301
road:
  - {from: [-60, 0], to: [110, 0], width_m: 7}
sidewalks:
  - {from: [-60, 4.5], to: [110, 4.5], width_m: 2, height_m: 0.15}
  - {from: [-60, -4.5], to: [110, -4.5], width_m: 2, height_m: 0.15}
obstacles:
  - {type: overhang, name: gantry, x: 15, y: 0, length_m: 0.8, width_m: 12, height_m: 0.8, bottom_m: 3.2}
  - {type: pole, x: 15, y: 5.8, height_m: 4.0}
  - {type: pole, x: 15, y: -5.8, height_m: 4.0}
  - {type: overhang, name: branch, x: 28, y: 2.0, length_m: 2.5, width_m: 3.0, height_m: 0.4, bottom_m: 2.6}
  - {type: cylinder, name: trunk, x: 28, y: 5.5, radius_m: 0.3, height_m: 3.2}
trajectory: {x: 0, y: 0, speed_mps: 6}
