# Squire Valleview Farm (thesis 10.2, Figure 24): a paved winding path and a gravel track
# (segment 2 here), sharp turns between them, GPS accurate only on some sections.
name: farm
rndf: ../../shared/data/rndf/swri_site_visit.rndf
preset: farm
route: {lanes: ["1.1", "2.1", "2.2", "1.1"]}
duration: 70.0
speed: 4.0
seeds: {world: 51, gps: 52, sensors: 53}
map_error: {offset: [0.3, 0.2], rotation_deg: 0.3}
gps:
  walk: 0.03
  noise: 0.05
  dropouts: [[25.0, 29.0]]
  poor: [{center: [60.0, 0.0], radius: 30.0, noise: 0.5, walk: 0.3}]
lighting: {sun_azimuth: 120, sun_elevation: 55, sky: 230}
ground: {resolution: 0.04, margin: 20}
