# Plum Brook (thesis 10.4, Figures 27-28): paved, unpainted, brush edges, a hand-painted
# centreline on half of each road, 3 m lanes, poor GPS in the woods, and an a priori map
# that drifts off the road: following the map alone leaves the lane.
name: plumbrook
rndf: ../../shared/data/rndf/swri_site_visit.rndf
preset: plumbrook
route: {lanes: ["1.1", "1.1"]}
start: {s: 0.0, lateral: 0.0, heading_error: 0.0}
duration: 80.0
speed: 5.0
seeds: {world: 11, gps: 12, sensors: 13}
map_error:
  offset: [0.4, -0.3]
  rotation_deg: 1.0
  scale: 1.004
  warp: {amplitude: 1.2, wavelength: 70}
gps:
  bias: [0.1, -0.05]
  walk: 0.015
  noise: 0.04
  dropouts: [[30.0, 32.0]]
  poor: [{center: [-40.0, 30.0], radius: 20.0, noise: 0.15, walk: 0.05}]
lighting: {sun_azimuth: 150, sun_elevation: 35, sky: 235}
ground: {resolution: 0.04, margin: 20}
