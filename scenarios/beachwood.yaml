# Beachwood (thesis 10.3, Figure 25): a torn-down medical centre's roads, overgrown and
# unpainted, with ragged grass edges and cracked pavement.
name: beachwood
rndf: ../../shared/data/rndf/swri_site_visit.rndf
preset: beachwood
route: {lanes: ["3.1", "3.2", "1.1"]}
duration: 60.0
speed: 4.0
seeds: {world: 31, gps: 32, sensors: 33}
map_error: {offset: [0.6, -0.4], rotation_deg: 0.4, warp: {amplitude: 0.6, wavelength: 60}}
gps: {walk: 0.03, noise: 0.06}
lighting: {sun_azimuth: 160, sun_elevation: 45, sky: 230}
ground: {resolution: 0.04, margin: 20}
