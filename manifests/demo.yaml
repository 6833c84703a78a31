# A runnable session of what exists today: a synthetic vehicle, a detector and a tracker.
#   dexlaunch check manifests/demo.yaml
#   dexlaunch up manifests/demo.yaml            (Ctrl-C to stop)
#   dexlaunch ps manifests/demo.yaml            (from another terminal)
#   dexlaunch attach manifests/demo.yaml detector --param wobble=0.5
session: demo
computers:
  - name: local
    listen: [tcp/127.0.0.1:7447]
defaults:
  restart: {policy: on-failure, max_restarts: 5, window_s: 60, backoff_s: 0.5}
  watchdog_s: 3.0
modules:
  - name: vehicle
    entry: dexlaunch.demo:DemoVehicle
    computer: local
    params: {rate_hz: 50, speed: 5.0, radius: 60.0}
  - name: detector
    entry: dexlaunch.demo:DemoDetector
    computer: local
    params: {rate_hz: 10, lane_width: 3.6}
    timeouts: {dex/vehicle/state: 0.2}
  - name: tracker
    entry: dexlaunch.demo:DemoTracker
    computer: local
