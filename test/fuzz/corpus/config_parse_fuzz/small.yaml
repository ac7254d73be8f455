sensors:
  - model: rs-helios
    mount: {x: 0, y: 0, z: 1.2, roll: 0, pitch: 5, yaw: 0}
grid: {rows: 100, cols: 100, vehicle_row: 50, vehicle_col: 50}
