name: warehouse
description: Warehouse floor 30 x 20 m with walls, pallets of boxes, racks and people walking.
seed: 1101
offroad_drivable: true
obstacles:
  - {type: wall, from: [-5, -10], to: [30, -10], height_m: 6, thickness_m: 0.3}
  - {type: wall, from: [-5, 10], to: [30, 10], height_m: 6, thickness_m: 0.3}
  - {type: wall, from: [30, -10], to: [30, 10], height_m: 6, thickness_m: 0.3}
  - {type: wall, from: [-5, -10], to: [-5, 10], height_m: 6, thickness_m: 0.3}
  - {type: box, name: pallet, x: 8, y: 3, length_m: 1.2, width_m: 1.0, height_m: 1.2}
  - {type: box, name: pallet, x: 8, y: -3.5, length_m: 1.2, width_m: 1.0, height_m: 0.8}
  - {type: box, name: pallet, x: 15, y: 2, length_m: 1.2, width_m: 1.0, height_m: 1.6, yaw_deg: 15}
  - {type: box, name: rack, x: 20, y: -7, length_m: 8, width_m: 1.2, height_m: 4}
  - {type: box, name: rack, x: 20, y: 7, length_m: 8, width_m: 1.2, height_m: 4}
  - {type: box, name: low-box, x: 12, y: -1, length_m: 0.5, width_m: 0.5, height_m: 0.3}
  - {type: pedestrian, x: 11, y: 1.5}
  - {type: pedestrian, x: 18, y: -2.5}
  - {type: pedestrian, x: 24, y: 3}
trajectory: {x: 0, y: 0, speed_mps: 2}
sensor: {mount: [0, 0, 1.2, 0, 0, 0]}
