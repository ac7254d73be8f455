name: open-area
description: Open gravel area with no road edge; reachable ground counts as drivable. Scattered obstacles.
seed: 808
ground: {roughness_m: 0.015, crossfall_percent: 1}
offroad_drivable: true
obstacles:
  - {type: box, x: 15, y: 6, length_m: 2, width_m: 2, height_m: 1.5, yaw_deg: 20}
  - {type: box, x: 25, y: -8, length_m: 3, width_m: 1, height_m: 1.0}
  - {type: cylinder, x: 35, y: 2, radius_m: 0.5, height_m: 2.0}
  - {type: pedestrian, x: 12, y: -4}
  - {type: car, x: 45, y: 10, yaw_deg: 70}
trajectory: {x: 0, y: 0, speed_mps: 4, yaw_rate_dps: 5}
