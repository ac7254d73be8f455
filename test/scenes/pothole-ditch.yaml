name: pothole-ditch
description: Potholes in the lane and a deep ditch across the road at 40 m (negative obstacles).
seed: 606
ground: {roughness_m: 0.01}
road:
  - {from: [-60, 0], to: [110, 0], width_m: 7}
holes:
  - {kind: pothole, x: 12, y: 0.5, radius_m: 0.6, depth_m: 0.2}
  - {kind: pothole, x: 20, y: -1.5, radius_m: 0.8, depth_m: 0.25}
  - {kind: pothole, x: 27, y: 1.8, radius_m: 0.5, depth_m: 0.15}
  - {kind: ditch, from: [40, -10], to: [40, 10], width_m: 2.0, depth_m: 0.8}
  - {kind: ditch, from: [-60, 5.5], to: [110, 5.5], width_m: 1.5, depth_m: 0.5}
trajectory: {x: 0, y: 0, speed_mps: 4}
