name: urban-curbs
description: Flat urban road, 7 m wide with a 2 % crossfall, 15 cm curbs and raised sidewalks, poles, a parked car.
seed: 101
ground: {crossfall_percent: 2}
road:
  - {from: [-60, 0], to: [110, 0], width_m: 7}
sidewalks:
  - {from: [-60, 4.75], to: [110, 4.75], width_m: 2.5, height_m: 0.15}
  - {from: [-60, -4.75], to: [110, -4.75], width_m: 2.5, height_m: 0.15}
obstacles:
  - {type: pole, x: 12, y: 4.5}
  - {type: pole, x: 32, y: -4.5}
  - {type: pole, x: 52, y: 4.5}
  - {type: car, x: 24, y: -2.4, yaw_deg: 0}
  - {type: pedestrian, x: 18, y: 5.0}
  - {type: wall, from: [-60, 6.3], to: [110, 6.3], height_m: 3.0, thickness_m: 0.3}
  - {type: wall, from: [-60, -6.3], to: [110, -6.3], height_m: 3.0, thickness_m: 0.3}
trajectory: {x: 0, y: 1.5, speed_mps: 8}
