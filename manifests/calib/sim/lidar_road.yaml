calibration_id: sim_lidar_road
kind: lidar
mount: {x: 0.0, y: 2.0, z: 0.9, pitch: -7.326406660169546, roll: 0.0, yaw: 0.0}
