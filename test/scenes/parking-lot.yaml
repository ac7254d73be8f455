name: parking-lot
description: Paved parking lot with two rows of parked cars, light poles and a curb island.
seed: 1001
road:
  - [[-30, -25], [60, -25], [60, 25], [-30, 25]]
sidewalks:
  - {from: [20, -12], to: [20, 12], width_m: 2, height_m: 0.15}
obstacles:
  - {type: car, x: 8, y: 6, yaw_deg: 90}
  - {type: car, x: 11, y: 6, yaw_deg: 90}
  - {type: car, x: 17, y: 6, yaw_deg: 88}
  - {type: car, x: 26, y: 6, yaw_deg: 90}
  - {type: car, x: 29, y: 6.3, yaw_deg: 92}
  - {type: car, x: 5, y: -6, yaw_deg: 90}
  - {type: car, x: 14, y: -6, yaw_deg: 90}
  - {type: car, x: 23, y: -6, yaw_deg: 91}
  - {type: car, x: 32, y: -6, yaw_deg: 90}
  - {type: pole, x: 20, y: 0}
  - {type: pole, x: 40, y: 12}
  - {type: pedestrian, x: 19.5, y: -3}
trajectory: {x: 0, y: 0, speed_mps: 3}
