# National Qualifying Event (thesis 10.5, Figures 31-32): painted lines, curbs and concrete
# barriers, little contrast between the road and the dirt beside it, hard shadows of trees and
# poles in a low sun, cracks. Maps and GPS were good at the NQE.
name: nqe
rndf: ../../shared/data/rndf/swri_site_visit.rndf
preset: nqe
route: {lanes: ["1.1", "1.1"]}
duration: 60.0
speed: 6.0
seeds: {world: 21, gps: 22, sensors: 23}
map_error: {offset: [0.1, 0.05], rotation_deg: 0.05}
gps: {walk: 0.01, noise: 0.03}
lighting: {sun_azimuth: 250, sun_elevation: 22, sky: 240, shadow_depth: 0.6}
ground: {resolution: 0.04, margin: 20}
