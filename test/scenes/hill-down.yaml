name: hill-down
description: The vehicle starts on a 12 % downhill grade that flattens out at the bottom 40 m ahead.
seed: 505
ground:
  profile: [[-60, 7.2], [0, 0.0], [30, -3.6], [45, -4.5], [110, -4.5]]
road:
  - {from: [-60, 0], to: [110, 0], width_m: 7}
grass:
  - {from: [-60, 5.0], to: [110, 5.0], width_m: 3, height_m: 0.25}
  - {from: [-60, -5.0], to: [110, -5.0], width_m: 3, height_m: 0.25}
obstacles:
  - {type: car, x: 35, y: 1.8, yaw_deg: 180}
  - {type: pedestrian, x: 20, y: -3.0}
trajectory: {x: -5, y: -1.5, speed_mps: 5}
