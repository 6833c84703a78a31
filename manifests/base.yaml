# The module list DEXTER's lane detection shares between the real robot (dexter.yaml) and the
# simulator (a sim manifest): which module runs where, with which inputs (thesis 4.5, Figure 4;
# 5.1). A manifest that includes this file gives the `computers:` (endpoints, hostnames) and
# overrides only the HAL backends (camera specs, SICK port, vehicle link) by module name.
#
# Placement (thesis Figure 4) and the choices the thesis leaves open:
# - macmini1: Lane Observer (shared with planning in 2007). CHOICE: the Road Tracker runs here
#   too, beside its only consumer, so the fused output never crosses the network; the vehicle
#   bridge (UDP link to the Vehicle Controller) runs here because the Lane Observer feeds it.
#   CHOICE: the Edge Crawler runs here on the front_center camera (6 mm; the thesis places it
#   on no computer in Figure 4; each front camera was wired to one computer to spread the load).
# - macmini2: Rake Edge Detector and Color Roadbed (Figure 4). CHOICE: on the front_left camera,
#   the widest lens (4.5 mm): the region methods need the whole road in view ("most of the
#   methods used on Dexter would benefit from a wider angle lens", 4.2), and that is the camera
#   they are measured on (tests/detectors/simdrive.py); Rake Edge meets its goal on either.
#   CHOICE: the Texture Road detector shares that camera and computer (a region method like
#   Color Roadbed).
# - ipd: the IPD vision appliance's Rake Edge (Sherlock) on the front_right camera.
# - pxi1: LIDAR Road, with the downward SICK LMS291-S14 wired to it (shared with obstacles).
# - pxi2: Side Camera Road Detectors (left, right) and the IR camera, all wired to it; the IR
#   camera runs the Color Roadbed method, which began as the IR road program (thesis 4.4).
# Recorders: each computer records the frames of its own cameras (they never cross the
# network); macmini1 records everything else.
session: dexter
multicast: false
grace_s: 5.0
defaults:
  restart: {policy: on-failure, max_restarts: 5, window_s: 60, backoff_s: 0.5, backoff_max_s: 10}
  watchdog_s: 3.0
  startup_s: 20.0

modules:
  # ---- macmini1 ------------------------------------------------------------------------------
  - name: lane_observer
    entry: modules.lane_observer.node:LaneObserverNode
    computer: macmini1
  - name: road_tracker
    entry: modules.road_tracker.node:RoadTrackerNode
    computer: macmini1
  - name: vehicle_bridge
    entry: hal.vehicle.bridge:VehicleBridge
    computer: macmini1
  - name: camera_front_center
    entry: hal.camera.node:CameraNode
    computer: macmini1
    params: {camera_id: front_center, calibration_id: front_center_6mm, spec: "sim:front_center"}
  - name: edge_crawler
    entry: modules.edge_crawler.node:EdgeCrawlerNode
    computer: macmini1
    params: {camera: front_center, calibration: calib/front_center.yaml}
  # ---- macmini2 ------------------------------------------------------------------------------
  - name: camera_front_left
    entry: hal.camera.node:CameraNode
    computer: macmini2
    params: {camera_id: front_left, calibration_id: front_left_4_5mm, spec: "sim:front_left"}
  - name: rake_edge
    entry: modules.rake_edge.node:RakeEdgeNode
    computer: macmini2
    params: {camera: front_left, calibration: calib/front_left.yaml}
  - name: color_roadbed
    entry: modules.color_roadbed.node:ColorRoadbedNode
    computer: macmini2
    params: {camera: front_left, calibration: calib/front_left.yaml}
  - name: texture_road
    entry: modules.texture_road.node:TextureRoadNode
    computer: macmini2
    params: {camera: front_left, calibration: calib/front_left.yaml}
  # ---- ipd (vision appliance) ----------------------------------------------------------------
  - name: camera_front_right
    entry: hal.camera.node:CameraNode
    computer: ipd
    params: {camera_id: front_right, calibration_id: front_right_8mm, spec: "sim:front_right"}
  - name: rake_edge_ipd
    entry: modules.rake_edge.node:RakeEdgeNode
    computer: ipd
    params: {camera: front_right, calibration: calib/front_right.yaml}
  # ---- pxi1 ----------------------------------------------------------------------------------
  - name: sick_road
    entry: hal.sick.node:SickNode
    computer: pxi1
    params: {port: /dev/ttyS0, baud: 500000, lidar_id: road, calibration: calib/lidar_road.yaml}
  - name: lidar_road
    entry: modules.lidar_road.node:LidarRoadNode
    computer: pxi1
    params: {lidar: road, calibration: calib/lidar_road.yaml}
  # ---- pxi2 ----------------------------------------------------------------------------------
  - name: camera_side_left
    entry: hal.camera.node:CameraNode
    computer: pxi2
    params: {camera_id: side_left, calibration_id: side_left_2mm, spec: "sim:side_left"}
  - name: camera_side_right
    entry: hal.camera.node:CameraNode
    computer: pxi2
    params: {camera_id: side_right, calibration_id: side_right_2mm, spec: "sim:side_right"}
  - name: side_camera_left
    entry: modules.side_camera.node:SideCameraNode
    computer: pxi2
    params: {camera: side_left, calibration: calib/side_left.yaml}
  - name: side_camera_right
    entry: modules.side_camera.node:SideCameraNode
    computer: pxi2
    params: {camera: side_right, calibration: calib/side_right.yaml}
  - name: camera_ir
    entry: hal.camera.node:CameraNode
    computer: pxi2
    params: {camera_id: ir, calibration_id: ir, encoding: mono8, spec: "sim:ir"}
  - name: color_roadbed_ir
    entry: modules.color_roadbed.node:ColorRoadbedNode
    computer: pxi2
    params: {camera: ir, calibration: calib/ir.yaml}

recorders:
  - {computer: macmini1, name: recorder_macmini1, exclude: ["dex/camera/**"], dir: logs}
  - {computer: macmini2, name: recorder_macmini2, topics: [dex/camera/front_left/frame], dir: logs}
  - {computer: ipd, name: recorder_ipd, topics: [dex/camera/front_right/frame], dir: logs}
  - {computer: pxi2, name: recorder_pxi2, topics: ["dex/camera/side_*/frame", dex/camera/ir/frame], dir: logs}
