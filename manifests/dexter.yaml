# DEXTER, the real robot: the five computers of thesis section 4.5 / Figure 4 and the real
# devices. The module list is shared with the simulator in base.yaml; this file gives the
# computers and overrides only the HAL backends (IIDC firewire cameras, the SICK's serial port).
#   dexlaunch check manifests/dexter.yaml
#   dexlaunch up manifests/dexter.yaml          (on each computer; it finds itself by hostname)
#   dexlaunch ps manifests/dexter.yaml          (from any of them)
# The addresses are the robot's private LAN; launchers dial each other's listen endpoints.
include: base.yaml

computers:
  - {name: macmini1, hostnames: [macmini1, dexter-mm1], listen: [tcp/192.168.10.11:7447]}
  - {name: macmini2, hostnames: [macmini2, dexter-mm2], listen: [tcp/192.168.10.12:7447]}
  - {name: ipd, hostnames: [ipd, dexter-ipd], listen: [tcp/192.168.10.13:7447]}
  - {name: pxi1, hostnames: [pxi1, dexter-pxi1], listen: [tcp/192.168.10.14:7447]}
  - {name: pxi2, hostnames: [pxi2, dexter-pxi2], listen: [tcp/192.168.10.15:7447]}

# DFK 21AF04 firewire cameras, 640x480 YUV 4:2:2 at 15 fps (thesis 4.2), by IIDC GUID.
modules:
  - name: camera_front_left
    params: {spec: "iidc:0x0007481300000101?mode=640x480_YUV422&fps=15"}
  - name: camera_front_center
    params: {spec: "iidc:0x0007481300000102?mode=640x480_YUV422&fps=15"}
  - name: camera_front_right
    params: {spec: "iidc:0x0007481300000103?mode=640x480_YUV422&fps=15"}
  - name: camera_side_left
    params: {spec: "iidc:0x0007481300000104?mode=640x480_YUV422&fps=15"}
  - name: camera_side_right
    params: {spec: "iidc:0x0007481300000105?mode=640x480_YUV422&fps=15"}
  - name: camera_ir
    params: {spec: "v4l2:/dev/video0?fps=15"}
  - name: sick_road
    params: {port: /dev/ttyUSB0}
