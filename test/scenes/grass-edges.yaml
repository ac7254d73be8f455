name: grass-edges
description: Asphalt road lined with dense 0.5 m grass on both sides, no curb; grass is clutter, not road.
seed: 1201
ground: {roughness_m: 0.01}
road:
  - {from: [-60, 0], to: [110, 0], width_m: 6}
grass:
  - {from: [-60, 6.5], to: [110, 6.5], width_m: 7, height_m: 0.5}
  - {from: [-60, -6.5], to: [110, -6.5], width_m: 7, height_m: 0.5}
obstacles:
  - {type: cylinder, name: tree, x: 20, y: 8, radius_m: 0.35, height_m: 6}
  - {type: cylinder, name: tree, x: 38, y: -7, radius_m: 0.3, height_m: 5}
trajectory: {x: 0, y: 0, speed_mps: 7}
