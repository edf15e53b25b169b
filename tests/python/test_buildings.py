"""Generated buildings lit by rules (tests/python/buildings.py), through the whole API with the
default options, scored region by region (issue 10 item 2): a ground floor lit unlike the floors
above, roof-edge lights, corner lights, a dark ground floor, a lit roof, tilted buildings.  The
expected lights are the example's rule applied to the target."""

import numpy as np
import pytest
from buildings import (
    Rule,
    blocks,
    box_and_round_tower,
    chamfered,
    light_building,
    polygon,
    prism,
    roofed,
    score_regions,
)
from shapes import box, rotation
from test_facades import transfer

TOWER = box((0, 0, 0), (8, 6, 18))
L_SHAPE = blocks([0, 6, 12, 18], [0, 6, 12], [[12, 12, 12], [12, 0, 0]])
COURTYARD = blocks([0, 6, 12, 18], [0, 6, 12, 18], [[9, 9, 9], [9, 0, 9], [9, 9, 9]])
LOW_WIDE = box((0, 0, 0), (30, 14, 6))
GABLE = roofed(12, 8, 6, 10, "gable")
SETBACK = blocks([0, 3, 12, 15], [0, 3, 9, 12], [[6, 6, 6], [6, 24, 6], [6, 6, 6]])

DOORS = Rule(ground_mode="doors")
ROOF_EDGE = Rule(upper=False, ground_mode="dark", roof_edge=1.5)
DARK_GROUND = Rule(spacing=2.5, floor=4.0, ground=5.0, ground_mode="dark")
LIT_ROOF = Rule(roof=2.0)

CASES = [
    # (name, example mesh, rule, target mesh, least found per region, most extra per region)
    ("doors -> L", TOWER, DOORS, L_SHAPE, 0.9, 0.1),
    ("doors -> courtyard", TOWER, DOORS, COURTYARD, 0.85, 0.15),
    ("doors -> gable", TOWER, DOORS, GABLE, 0.95, 0.05),
    ("doors -> hexagon", TOWER, DOORS, prism(polygon(6, 6), 0, 12), 0.85, 0.15),
    ("roof edge -> low wide", box((0, 0, 0), (12, 8, 9)), ROOF_EDGE, LOW_WIDE, 0.95, 0.05),
    ("roof edge -> L", box((0, 0, 0), (12, 8, 9)), ROOF_EDGE, L_SHAPE, 0.95, 0.05),
    ("dark ground -> gable", box((0, 0, 0), (12, 10, 21)), DARK_GROUND, GABLE, 0.95, 0.05),
    ("lit roof -> low wide", box((0, 0, 0), (16, 12, 6)), LIT_ROOF, LOW_WIDE, 0.9, 0.1),
    ("corners -> L", TOWER, Rule(corners=True), L_SHAPE, 0.9, 0.05),
    # Pitched roofs are a region kind of their own: an example lighting only its flat roof
    # leaves them dark (main: the flat roof's lattice on every slope, 36-40 lights).
    ("lit flat roof -> gable", box((0, 0, 0), (16, 12, 6)), LIT_ROOF, GABLE, 0.95, 0.05),
    ("lit flat roof -> hipped", box((0, 0, 0), (16, 12, 6)), LIT_ROOF,
     roofed(14, 9, 9, 12, "hipped"), 0.95, 0.05),
    # One lit facing shows one wall width: its margin is read as a least margin, so a wider wall
    # gets as many columns as fit (main: the 8 m wall's 1 m margin kept, 6 of 7 columns, found 0).
    ("one facing -> tower", TOWER, Rule(facing=(0, -1)), box((0, 0, 0), (10, 10, 30)), 0.95,
     0.05),
    # An octagon's 45-degree facets face halfway between the lit facing and an unlit one: dark
    # (main: lit, 18 lights for 12, found 0).
    ("one facing -> octagon", TOWER, Rule(facing=(0, -1)), prism(polygon(8, 7), 0, 9), 0.95,
     0.05),
    # Doors 4 m apart: their least margin is the windows' (the wall rows' ranges meet), so a
    # 5.4 m octagon facet takes two doors (session 7: the doors' own 0.3 x 4 m prior, one door
    # per facet, found 0.80).
    ("doors -> octagon", TOWER, DOORS, prism(polygon(8, 7), 0, 9), 0.95, 0.05),
    # 5.4 m facets 9 m high are under a quarter of the example's smallest lit wall box (10 x 21)
    # but as tall as a quarter of its walls: lit (main: none, found 0.00).
    ("dark ground -> octagon", box((0, 0, 0), (12, 10, 21)), DARK_GROUND,
     prism(polygon(8, 7), 0, 9), 0.95, 0.05),
    # A region's box stops at its concave corners: the plinth's roof below the tower's walls and
    # a courtyard's floor-level faces behind its inner walls do not stretch it (main: the 6 m
    # upper walls a column too wide, found 0.88 / 0.75).
    ("windows -> setback", TOWER, Rule(), SETBACK, 0.95, 0.05),
    ("corners -> courtyard", TOWER, Rule(corners=True), COURTYARD, 0.95, 0.05),
    # A wall row is laid on the wall's run at its height: a gable end's upper corner lights at
    # the pentagon's sides, a shed side's roof-edge light where the slope leaves room (main: on
    # the box's corners, off the wall, found 0.80 / 0.89).
    ("corners -> gable", TOWER, Rule(corners=True), GABLE, 0.95, 0.05),
    ("roof edge -> shed", box((0, 0, 0), (12, 8, 9)), ROOF_EDGE, roofed(12, 8, 6, 9, "shed"),
     0.95, 0.05),
    # A flat roof's lattice runs along the walls facing like the example's, not along an
    # octagon's 45-degree facets (main: turned 45 degrees, roof found 0.25).
    ("lit roof -> octagon", box((0, 0, 0), (16, 12, 6)), LIT_ROOF, prism(polygon(8, 7), 0, 9),
     0.95, 0.05),
    # A fixed inset is one clearance for every facing, the smallest margin seen: the 2.5 m
    # lattice's 1.00 m (12 m walls) and 1.25 m (10 m walls) give 6 m walls three columns on
    # every facing (main: two on the facings of the 10 m walls, found 0.77 / 0.57).
    ("dark ground -> L", box((0, 0, 0), (12, 10, 21)), DARK_GROUND, L_SHAPE, 0.95, 0.05),
    ("dark ground -> setback", box((0, 0, 0), (12, 10, 21)), DARK_GROUND, SETBACK, 0.95, 0.05),
    # A row's run is the wall's width half a window's height above and below it (a prior of
    # 0.26 x the floor height): corner lights on a shed's sloped sides stand where the rule's
    # windows end (main: the run a voxel above, 0.7 m nearer the slope, found 0.91 / extra 0.09).
    ("corners -> shed", TOWER, Rule(corners=True), roofed(12, 8, 6, 9, "shed"), 0.95, 0.05),
    # A narrow facet is judged against the smallest lit wall of any facing: a chamfer's 2.8 m
    # facet at 45 degrees is over a quarter of the 10 m walls whichever sector it falls to (main:
    # two of four under the 12 m walls' sector left dark, found 0.86).
    ("dark ground -> chamfered", box((0, 0, 0), (12, 10, 21)), DARK_GROUND,
     prism(chamfered(12, 8, 2), 0, 12), 0.95, 0.05),
]


def check(name, mesh, got, expected, rule, least_found, most_extra):
    """No light on a region the rule leaves dark; over the whole target, found >= least_found
    and extra <= most_extra; per region of 6 or more expected lights, density within 25 %."""
    regions = score_regions(*mesh, got, expected, rule.ground, 0.3 * rule.spacing)
    found = extra = total = 0.0
    for key, s in regions.items():
        if s["expected"] == 0:
            assert s["got"] == 0, (name, key, s)
            continue
        total += s["expected"]
        found += s["found"] * s["expected"]
        extra += s["extra"] * s["expected"]
        if s["expected"] >= 6:
            assert 0.75 <= s["density"] <= 1.25, (name, key, s)
    assert found / total >= least_found, (name, found / total, regions)
    assert extra / total <= most_extra, (name, extra / total, regions)
    return regions


@pytest.mark.parametrize(("name", "example", "rule", "target", "found", "extra"), CASES,
                         ids=[c[0] for c in CASES])
def test_generated_buildings_region_by_region(name, example, rule, target, found, extra):
    lights = light_building(*example, rule)
    expected = light_building(*target, rule)
    got = transfer(example, lights, target)
    check(name, target, got, expected, rule, found, extra)


def test_a_dark_ground_floor_leaves_a_one_storey_block_dark():
    """Ground floor 5 m high and dark, 4 m floors above: a 6 m block has no upper floor."""
    example = box((0, 0, 0), (12, 10, 21))
    got = transfer(example, light_building(*example, DARK_GROUND), LOW_WIDE)
    assert len(light_building(*LOW_WIDE, DARK_GROUND)) == 0
    assert len(got) == 0


@pytest.mark.parametrize(("target", "axis", "degrees"),
                         [(box((0, 0, 0), (16, 8, 10)), (1, 0, 0), 20),
                          (box((0, 0, 0), (16, 8, 10)), (1, 1, 0), 35),
                          (L_SHAPE, (0, 1, 0), 20),
                          (box((0, 0, 0), (10, 10, 30)), (1, 0, 0), 90)],
                         ids=["block 20 deg", "block 35 deg", "L 20 deg",
                              "tower lying"])  # fmt: skip
@pytest.mark.parametrize("rule", [Rule(), DOORS], ids=["windows", "doors"])
def test_tilted_buildings_are_laid_region_by_region(target, axis, degrees, rule):
    """A building of other proportions than the example, tilted: laid about its own up (its
    principal axis nearest world up), scored in its upright frame.  A 10 x 10 x 30 tower lying
    on its side (90 degrees) stands upright on world up too, as a 10 m high block: it is lit as a
    tower lying down, its windows turned with it, because its box is a stretched copy of the
    example tower's (like_proportioned; main lit it as a low block, found 0.00)."""
    lights = light_building(*TOWER, rule)
    expected = light_building(*target, rule)
    about = target[0].mean(axis=0)
    R = rotation(axis, np.radians(degrees))
    tilted = ((target[0] - about) @ R.T + about, target[1])
    got = transfer(TOWER, lights, tilted)
    upright = (got - about) @ R + about
    check(f"tilted {degrees}", target, upright, expected, rule, 0.9, 0.1)


def test_a_tilted_example_lights_upright_targets():
    about = TOWER[0].mean(axis=0)
    R = rotation((1, 0, 0), np.radians(20))
    example = ((TOWER[0] - about) @ R.T + about, TOWER[1])
    lights = (light_building(*TOWER, DOORS) - about) @ R.T + about
    for target in (L_SHAPE, GABLE):
        got = transfer(example, lights, target)
        check("tilted example", target, got, light_building(*target, DOORS), DOORS, 0.85, 0.15)


@pytest.mark.parametrize("model", ["lanternSingle", "gravestoneCross"])
def test_a_dozen_lights_scattered_on_a_box_like_prop_stay_with_the_mst(model):
    """A dozen hand-placed lamps spread over a box-like prop fit some lattice on every facing,
    but they are no facade: auto keeps the MST (which keeps their places on a stretched copy)
    rather than the facade path (found 0.00 and 0.25 on these two when it took them)."""
    import pathlib
    import sys

    from light_transfer import api, meshes

    root = pathlib.Path(__file__).resolve().parents[2]
    sys.path.insert(0, str(root / "benchmarks"))
    try:
        import hidden_pairs
    finally:
        sys.path.remove(str(root / "benchmarks"))
    V, F, _ = meshes.read_mesh(root / "tests/data/kenney_graveyard_kit/obj" / f"{model}.obj")
    example = api.Mesh(np.asarray(V, float), np.asarray(F, np.int32), model)
    lights = hidden_pairs.scattered(example)
    stretch = np.diag([1.3, 1.0, 1.0])
    target = api.Mesh(example.vertices @ stretch, example.faces, "stretched")
    options = api.TransferOptions(reuse_copies=False)
    from shapes import light_set

    r = api.transfer([example], api.Lights(**light_set(lights)), [target], options)
    assert set(r.method) == {"mst"}, set(r.method)
    from shapes import found_extra

    spacing = np.median(np.sort(np.linalg.norm(lights[:, None] - lights[None], axis=2), 1)[:, 1])
    found, extra = found_extra(r.lights.positions, lights @ stretch, 0.25 * spacing)
    assert found >= 0.9 and extra <= 0.1, (found, extra)


def test_a_box_joined_to_a_round_tower_gets_the_box_lattice():
    """The round tower and the box are two parts of the segmented target; the box lies 1.30 from
    the example tower, past the default 1.2, and both read as buildings (and so does the whole
    target), so it is matched and laid region by region (main: the box unlit, found 0.00).  The
    rule lights no window on the tower's 64 narrow facets; the tower, matched at 0.62, takes the
    texture synthesis, which places no corner lights on it."""
    target = box_and_round_tower(10, 8, 12, 3, 15)
    rule = Rule(corners=True)
    got = transfer(TOWER, light_building(*TOWER, rule), target)
    check("box + round tower", target, got, light_building(*target, rule), rule, 0.95, 0.05)



def test_a_box_joined_to_a_round_tower_stands_on_world_up_from_a_flat_example():
    """The lit-roof example (16 x 12 x 6) and the box + round tower have principal boxes within
    15 % of one ratio, but the tower turns the target's principal frame 27 degrees off its walls,
    so the frame says nothing of its up: it stands on world up (session 7: laid about +y, its
    roof's lattice on a wall, lights on its underside, found 0.00)."""
    example = box((0, 0, 0), (16, 12, 6))
    target = box_and_round_tower(10, 8, 12, 3, 15)
    got = transfer(example, light_building(*example, LIT_ROOF), target)
    check("lit roof -> box + round tower", target, got, light_building(*target, LIT_ROOF),
          LIT_ROOF, 0.9, 0.1)


def test_a_box_joined_to_a_round_tower_stands_on_world_up_from_roof_edge_lights():
    """The segmented target's box (10 x 8 x 12) and the roof-edge example (12 x 8 x 9) have
    principal boxes within 11 % of one ratio with the example's up along the box's x: read as
    the example lying on its side, its roof-edge row ran down the box's corner (main: found 0.21,
    lights on its roof and underside).  A reading that lays a target down takes a copy within
    the measurement only (kLyingCopySpread)."""
    example = box((0, 0, 0), (12, 8, 9))
    target = box_and_round_tower(10, 8, 12, 3, 15)
    got = transfer(example, light_building(*example, ROOF_EDGE), target)
    check("roof edge -> box + round tower", target, got, light_building(*target, ROOF_EDGE),
          ROOF_EDGE, 0.95, 0.05)


def test_a_round_tower_joined_to_a_box_gets_windows_at_the_sills():
    """The round tower of the segmented box + round tower takes the texture synthesis from the
    example tower (8 x 6 x 18), whose floors count from its base: rows registered base to base,
    in a frame standing as the example's (the tower's axis sign is the alignment's guess), so
    one row per floor that fits at the sill heights and none on its base edge or undersides
    (main: rows at 0, 3, ..., 15 m, six rows for five floors, six lights on its underside)."""
    from buildings import region_of

    target = box_and_round_tower(10, 8, 12, 3, 15)
    rule = Rule()
    got = transfer(TOWER, light_building(*TOWER, rule), target)
    regions = region_of(*target, got, rule.ground)
    assert not any(r in ("roof", "underside") for r in regions), sorted(set(regions))
    # The tower's lights stand 5 cm off its 3 m radius (the box's +x wall ones do not).
    tower = got[np.abs(np.hypot(got[:, 0] - 13, got[:, 1] - 4) - 3.05) < 0.07]
    rows, counts = np.unique(np.round((tower[:, 2] - 1.5) / 3.0), return_counts=True)
    sills = 1.5 + 3.0 * rows[:, None]
    assert list(rows) == [0, 1, 2, 3, 4], (rows, counts)
    assert np.all(np.abs(tower[:, 2][None] - sills).min(axis=0) <= 0.45), tower[:, 2]
    # The example's density: 2 pi 3 m / 1.5 m = 12.6 windows a floor.
    assert np.all((counts >= 10) & (counts <= 14)), counts


def test_a_rule_lights_the_floors_that_fit_under_each_wall():
    """A wall's floors fit under its own top: the 12 m box beside a 15 m round tower gets the
    windows of the 12 m box standing alone (the rule, by the tower's top, gave it a 9-13 m floor
    its roof cuts, and the transfer, which lays it as a 12 m box, found 0.50)."""
    alone = light_building(*box((0, 0, 0), (10, 8, 12)), DARK_GROUND)
    joined = light_building(*box_and_round_tower(10, 8, 12, 3, 15), DARK_GROUND)
    assert len(alone) == 14
    np.testing.assert_allclose(np.unique(np.round(joined, 6), axis=0),
                               np.unique(np.round(alone, 6), axis=0))


@pytest.mark.parametrize(("axis", "degrees"), [((1, 0, 0), 90), ((0, 1, 0), -90), ((0, 1, 0), 90)],
                         ids=["x 90", "y -90", "y 90"])  # fmt: skip
def test_a_lying_tower_with_a_penthouse_stands_on_its_base(axis, degrees):
    """A 10 x 10 x 24 tower with a 6 x 6 x 4 penthouse, lying on its side, from the plain tower's
    doors: its top is its narrower end (end_width_ratio; the example's ends are alike), so its
    doors go at its base whichever way it lies.  Its square footprint ties its short principal
    axes, so its frame may fall 45 degrees off its walls (axes_on_regions with the variances).
    Main: found 0.00 lying one way about y (upside down), 0.00 the other (stood on world up as
    a low block).  One target part, as the segmentation does not decide the top."""
    from light_transfer import api

    tower = blocks([0, 2, 8, 10], [0, 2, 8, 10], [[24, 24, 24], [24, 28, 24], [24, 24, 24]])
    lights = light_building(*TOWER, DOORS)
    expected = light_building(*tower, DOORS)
    about = tower[0].mean(axis=0)
    R = rotation(axis, np.radians(degrees))
    lying = api.Mesh((tower[0] - about) @ R.T + about, tower[1])
    k = len(lights)
    lit = api.Lights(lights, np.tile([1.0, 0.8, 0.5], (k, 1)), np.full(k, 20.0), np.full(k, 0.05))
    options = api.TransferOptions(segment_targets=False)
    got = api.transfer([api.Mesh(*TOWER)], lit, [lying], options).lights.positions
    check(f"lying {degrees}", tower, (got - about) @ R + about, expected, DOORS, 0.9, 0.1)
