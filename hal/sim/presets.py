"""Site presets: the road surfaces of thesis section 10, each with the difficulty it names.

- `nqe` (10.5): painted lines, curbs and concrete barriers, low contrast with the dirt beside
  the road, hard shadows, cracks.
- `plumbrook` (10.4): paved and unpainted, no consistent road/brush boundary, a hand-painted
  dashed centreline on part of the road, 3 m lanes.
- `beachwood` (10.3): overgrown, unpainted, ragged grass edges.
- `quad` (10.1): no paint, widths that vary, cobblestone patches, grass borders, sidewalks
  parallel to the road, pedestrians optional.
- `farm` (10.2): a gravel track and a paved winding path with sharp turns.

Colours are BGR 0..255. Distances are metres. Reflectivities are LMS291 0..255 (thesis 4.3).
"""

from __future__ import annotations

from dataclasses import dataclass

BGR = tuple[int, int, int]


@dataclass(frozen=True)
class Surface:
    """A ground material: colour, texture and how a LIDAR sees it."""

    color: BGR
    grain: float = 10.0  # amplitude of fine (cm) noise, grey levels
    patches: float = 10.0  # amplitude of 0.5-5 m blotches, grey levels
    reflectivity: int = 60


ASPHALT = Surface((92, 94, 96), 9.0, 10.0, 55)
CONCRETE = Surface((150, 155, 158), 7.0, 8.0, 95)
GRASS = Surface((45, 110, 70), 22.0, 20.0, 30)
BRUSH = Surface((40, 85, 70), 28.0, 26.0, 28)
DIRT = Surface((95, 110, 122), 14.0, 14.0, 50)
GRAVEL = Surface((120, 128, 134), 34.0, 12.0, 65)
COBBLE = Surface((100, 108, 120), 14.0, 8.0, 60)


@dataclass(frozen=True)
class Preset:
    """How the ground of one site looks and is shaped."""

    name: str
    road: Surface = ASPHALT
    shoulder: Surface = GRASS
    lane_width: float | None = None  # override of the RNDF's width, m
    width_variation: float = 0.0  # +- m of slow lane-width change along the road
    edge_ragged: float = 0.0  # +- m of ragged road edge (grass creeping over)
    edge_soft: float = 0.05  # m over which road blends into shoulder
    paint_edges: bool = False  # white lines at the outer road edges
    paint_center: bool = False  # yellow (solid) line between opposing lanes
    center_dashed: bool = False  # centre line dashed (3 m on, 6 m off)
    center_color: BGR = (40, 200, 230)
    paint_fraction: float = 1.0  # share of each road's length that is painted (from its start)
    paint_width: float = 0.12
    curb_height: float = 0.0  # m, at the outer road edge (LIDAR sees it)
    curb_width: float = 0.0  # visible concrete top, m
    barrier_offset: float = 0.0  # m beyond the road edge; 0 = no barrier
    barrier_width: float = 0.6
    barrier_height: float = 0.8
    sidewalk_offset: float = 0.0  # m beyond the road edge; 0 = no sidewalk
    sidewalk_width: float = 1.5
    cobble_fraction: float = 0.0  # share of road length paved with cobblestones
    gravel_segments: bool = False  # segments with an even id are a gravel track
    cracks_per_100m: float = 0.0
    trees_per_100m: float = 4.0  # trees beside the road, casting shadows
    hard_shadows: bool = False
    poles_per_100m: float = 0.0  # thin hard pole shadows across the road
    pedestrians: int = 0


PRESETS: dict[str, Preset] = {
    "nqe": Preset(
        "nqe", road=ASPHALT, shoulder=Surface((100, 112, 120), 12.0, 10.0, 50),  # dirt ~ asphalt
        paint_edges=True, paint_center=True, curb_height=0.15, curb_width=0.15,
        barrier_offset=1.5, cracks_per_100m=25.0, trees_per_100m=6.0, hard_shadows=True,
        poles_per_100m=3.0,
    ),
    "plumbrook": Preset(
        "plumbrook", road=Surface((98, 100, 102), 10.0, 12.0, 55), shoulder=BRUSH, lane_width=3.0,
        edge_ragged=0.35, edge_soft=0.25, paint_center=True, center_dashed=True,
        center_color=(215, 225, 228), paint_fraction=0.5, paint_width=0.1, trees_per_100m=10.0,
    ),
    "beachwood": Preset(
        "beachwood", road=Surface((105, 108, 110), 14.0, 18.0, 55), shoulder=GRASS,
        edge_ragged=0.6, edge_soft=0.15, cracks_per_100m=10.0, trees_per_100m=3.0,
    ),
    "quad": Preset(
        "quad", road=Surface((110, 112, 115), 10.0, 14.0, 58), shoulder=GRASS,
        width_variation=0.8, edge_soft=0.05, sidewalk_offset=2.0, cobble_fraction=0.25,
        trees_per_100m=12.0,
    ),
    "farm": Preset(
        "farm", road=ASPHALT, shoulder=GRASS, gravel_segments=True, edge_ragged=0.15,
        edge_soft=0.1, trees_per_100m=2.0,
    ),
}


def preset(name: str) -> Preset:
    try:
        return PRESETS[name]
    except KeyError:
        raise KeyError(f"unknown preset {name!r}; known: {', '.join(sorted(PRESETS))}") from None
