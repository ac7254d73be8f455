name: hill-up
description: Flat approach then a 15 % climb to a crest at 60 m; the road beyond the crest is hidden.
seed: 404
ground:
  profile: [[-60, 0], [10, 0], [20, 1.0], [50, 5.5], [60, 6.5], [110, 6.5]]
road:
  - {from: [-60, 0], to: [110, 0], width_m: 7}
sidewalks:
  - {from: [-60, 4.5], to: [110, 4.5], width_m: 2, height_m: 0.15}
  - {from: [-60, -4.5], to: [110, -4.5], width_m: 2, height_m: 0.15}
obstacles:
  - {type: car, x: 40, y: -1.8, yaw_deg: 0}
  - {type: pole, x: 30, y: 4.2}
trajectory: {x: 0, y: 1.5, speed_mps: 6}
