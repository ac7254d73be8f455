name: bird-one-frame
description: Straight road; a bird-sized object crosses 1 m above the lane in frame 2 only (fusion must not keep it).
seed: 909
road:
  - {from: [-60, 0], to: [110, 0], width_m: 7}
sidewalks:
  - {from: [-60, 4.5], to: [110, 4.5], width_m: 2, height_m: 0.12}
  - {from: [-60, -4.5], to: [110, -4.5], width_m: 2, height_m: 0.12}
obstacles:
  - {type: box, name: bird, x: 9, y: 0.5, length_m: 0.35, width_m: 0.5, height_m: 0.2, bottom_m: 0.9, frames: [2, 2]}
  - {type: box, name: debris, x: 14, y: -1.0, length_m: 0.4, width_m: 0.4, height_m: 0.3, frames: [3, 3]}
trajectory: {x: 0, y: 0, speed_mps: 8}
