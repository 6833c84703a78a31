# The simulated DEXTER (sim.yaml) with its tier-1 road detectors live (thesis 5.2, 6, 7): each
# detector reads its camera's frames (or the LIDAR's scans) from the bus as on the robot, with
# base.yaml's camera assignment, and the world node scores every report against the truth at
# its capture pose (hal.sim.detector_score). The scorecard then has a line per detector.
#   dexlaunch up manifests/sim_detectors.yaml
# The calibrations are the simulated rig's (`dexlaunch sim calibrations scenarios/plumbrook.yaml
# -o manifests/calib/sim`). All 20 processes on one 2-core machine use it fully: the detectors
# keep only the newest frame, so they run below the cameras' 15 Hz when the CPU is short. The
# detectors' tracker/context input stays stale (listed in `dexlaunch ps`) until the Road Tracker
# exists; it is optional, they work without it (issue 9).
include: sim.yaml
modules:
  - name: edge_crawler
    entry: modules.edge_crawler.node:EdgeCrawlerNode
    computer: sim
    params: {camera: front_center, calibration: manifests/calib/sim/front_center.yaml}
  - name: rake_edge
    entry: modules.rake_edge.node:RakeEdgeNode
    computer: sim
    params: {camera: front_left, calibration: manifests/calib/sim/front_left.yaml}
  - name: color_roadbed
    entry: modules.color_roadbed.node:ColorRoadbedNode
    computer: sim
    params: {camera: front_left, calibration: manifests/calib/sim/front_left.yaml}
  - name: texture_road
    entry: modules.texture_road.node:TextureRoadNode
    computer: sim
    params: {camera: front_left, calibration: manifests/calib/sim/front_left.yaml}
  - name: rake_edge_ipd
    entry: modules.rake_edge.node:RakeEdgeNode
    computer: sim
    params: {camera: front_right, calibration: manifests/calib/sim/front_right.yaml}
  - name: side_camera_left
    entry: modules.side_camera.node:SideCameraNode
    computer: sim
    params: {camera: side_left, calibration: manifests/calib/sim/side_left.yaml}
  - name: side_camera_right
    entry: modules.side_camera.node:SideCameraNode
    computer: sim
    params: {camera: side_right, calibration: manifests/calib/sim/side_right.yaml}
  - name: lidar_road
    entry: modules.lidar_road.node:LidarRoadNode
    computer: sim
    params: {lidar: road, calibration: manifests/calib/sim/lidar_road.yaml}
