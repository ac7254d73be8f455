name: dirt-road-rough
description: Rough unpaved road with bumps; the vehicle pitches and rolls on it. Low terrain beside the road.
seed: 202
ground: {roughness_m: 0.04, roughness_wavelength_m: 2.0, grade_percent: 3}
road:
  - {from: [-60, 0], to: [110, 0], width_m: 5}
bumps:
  - {x: 6, y: 1.0, radius_m: 1.2, height_m: 0.12}
  - {x: 14, y: -1.2, radius_m: 1.5, height_m: -0.10}
  - {x: 22, y: 0.5, radius_m: 1.0, height_m: 0.10}
  - {x: 35, y: -0.8, radius_m: 2.0, height_m: 0.15}
grass:
  - {from: [-60, 4.5], to: [110, 4.5], width_m: 4, height_m: 0.35}
  - {from: [-60, -4.5], to: [110, -4.5], width_m: 4, height_m: 0.35}
obstacles:
  - {type: cylinder, x: 28, y: 7, radius_m: 0.3, height_m: 5}
  - {type: cylinder, x: 44, y: -7.5, radius_m: 0.4, height_m: 6}
trajectory: {x: 0, y: 0, speed_mps: 6, sway_roll_deg: 2.5, sway_pitch_deg: 1.5, sway_period_s: 0.7}
