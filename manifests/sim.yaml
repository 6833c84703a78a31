# The simulated DEXTER on one machine (issue 8; docs/sim.md): the world, the five cameras of
# thesis 4.2 (sim: backend), the road LIDAR through the real chain (world scans -> the SICK
# LMS291 emulator on a pseudo-terminal -> the hal.sick driver node), the simulated vehicle
# controller and the UDP bridge to it (thesis 5.2.2), and a map-only path source that drives on
# the a priori map (the Lane Observer replaces it later).
#   dexlaunch check manifests/sim.yaml
#   dexlaunch up manifests/sim.yaml      (from the repo root; after the scenario's duration
#                                        sim_world prints the scorecard, JSON + PNG go to
#                                        /tmp/dexter_sim, and the session ends by itself)
# Another scenario: replace scenarios/plumbrook.yaml below (or overlay this file).
# Not yet here: base.yaml's detectors, Road Tracker and Lane Observer (their modules and
# calibrations are still being written); include base.yaml once they land.
session: sim
grace_s: 5.0
computers:
  - name: sim
    listen: [tcp/127.0.0.1:7448]
defaults:
  restart: {policy: on-failure, max_restarts: 3, window_s: 60, backoff_s: 0.5}
  watchdog_s: 5.0
  startup_s: 60.0  # the first start builds the ground raster (a few seconds, then cached)

modules:
  - name: sim_world
    entry: hal.sim.world_node:SimWorld
    computer: sim
    params: {scenario: scenarios/plumbrook.yaml, out_dir: /tmp/dexter_sim, exit_when_scored: true}
    ends_session: true  # the session ends with the scorecard
  - name: sim_vehicle
    entry: hal.sim.vehicle_node:ScenarioVehicle
    computer: sim
    params: {scenario: scenarios/plumbrook.yaml, listen: "127.0.0.1:47000", send_to: "127.0.0.1:47001"}
  - name: vehicle_bridge
    entry: hal.vehicle.bridge:VehicleBridge
    computer: sim
    params: {listen: "127.0.0.1:47001", controller: "127.0.0.1:47000"}
  - name: map_path
    entry: hal.sim.map_path:MapPathSource
    computer: sim
    params: {scenario: scenarios/plumbrook.yaml, rate_hz: 10}
  - name: sim_lidar
    entry: hal.sim.lidar_node:SimLidar
    computer: sim
    params: {scenario: scenarios/plumbrook.yaml, link: /tmp/dexter_sim_lms}
  - name: sick_road
    entry: hal.sick.node:SickNode
    computer: sim
    params: {port: /tmp/dexter_sim_lms, baud: 500000, lidar_id: road}
  - name: camera_front_left
    entry: hal.camera.node:CameraNode
    computer: sim
    params: {camera_id: front_left, calibration_id: sim_front_left,
             spec: "sim:front_left?scenario=scenarios/plumbrook.yaml"}
  - name: camera_front_center
    entry: hal.camera.node:CameraNode
    computer: sim
    params: {camera_id: front_center, calibration_id: sim_front_center,
             spec: "sim:front_center?scenario=scenarios/plumbrook.yaml"}
  - name: camera_front_right
    entry: hal.camera.node:CameraNode
    computer: sim
    params: {camera_id: front_right, calibration_id: sim_front_right,
             spec: "sim:front_right?scenario=scenarios/plumbrook.yaml"}
  - name: camera_side_left
    entry: hal.camera.node:CameraNode
    computer: sim
    params: {camera_id: side_left, calibration_id: sim_side_left,
             spec: "sim:side_left?scenario=scenarios/plumbrook.yaml"}
  - name: camera_side_right
    entry: hal.camera.node:CameraNode
    computer: sim
    params: {camera_id: side_right, calibration_id: sim_side_right,
             spec: "sim:side_right?scenario=scenarios/plumbrook.yaml"}

recorders:
  # Everything but the camera frames, from the start: `dexlaunch eval` scores the file.
  - {computer: sim, name: recorder_sim, exclude: ["dex/camera/**"], dir: /tmp/dexter_sim/logs,
     params: {autostart: true}}
