name: rural-narrow
description: Narrow 3.5 m rural road with obstacles close on both sides and a ditch on the right.
seed: 303
ground: {roughness_m: 0.01, crossfall_percent: -1.5}
road:
  - {from: [-60, 0], to: [110, 0], width_m: 3.5}
holes:
  - {kind: ditch, from: [-60, -3.2], to: [110, -3.2], width_m: 1.6, depth_m: 0.6}
obstacles:
  - {type: box, x: 10, y: 2.6, length_m: 1.0, width_m: 0.8, height_m: 1.0}
  - {type: box, x: 18, y: -2.0, length_m: 0.6, width_m: 0.4, height_m: 0.9}
  - {type: pole, x: 25, y: 2.3}
  - {type: pole, x: 33, y: -2.1}
  - {type: wall, from: [40, 2.4], to: [55, 2.4], height_m: 1.2, thickness_m: 0.4}
  - {type: car, x: 62, y: 3.4, yaw_deg: 5}
  - {type: pedestrian, x: 48, y: -2.2}
trajectory: {x: 0, y: 0, speed_mps: 7}
