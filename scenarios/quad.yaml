# Case quad (thesis 10.1, Figures 21-23): no paint, road widths that vary, cobblestone patches,
# grass borders, sidewalks beside the road, trees, and very poor GPS under them. The map was
# drawn from tree-covered satellite images.
name: quad
rndf: ../../shared/data/rndf/swri_site_visit.rndf
preset: quad
route: {lanes: ["1.2", "1.2"]}
duration: 60.0
speed: 3.0
pedestrians: 40
seeds: {world: 41, gps: 42, sensors: 43}
map_error: {offset: [0.8, 0.6], rotation_deg: -0.7, scale: 0.996, warp: {amplitude: 1.0, wavelength: 50}}
gps:
  walk: 0.08
  noise: 0.2
  poor: [{center: [0.0, 0.0], radius: 60.0, noise: 0.6, walk: 0.2}]
lighting: {sun_azimuth: 200, sun_elevation: 50, sky: 235}
ground: {resolution: 0.04, margin: 20}
