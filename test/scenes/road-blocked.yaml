name: road-blocked
description: A row of 0.9 m barriers closes the road 30 m ahead; the road behind it is visible but not reachable.
seed: 707
road:
  - {from: [-60, 0], to: [110, 0], width_m: 7}
sidewalks:
  - {from: [-60, 4.5], to: [110, 4.5], width_m: 2, height_m: 0.15}
  - {from: [-60, -4.5], to: [110, -4.5], width_m: 2, height_m: 0.15}
obstacles:
  - {type: box, name: barrier, x: 30, y: 0, length_m: 0.6, width_m: 11, height_m: 0.9}
  - {type: car, x: 45, y: 1.8}
trajectory: {x: 0, y: 0, speed_mps: 3}
