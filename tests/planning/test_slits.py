"""Slits: gaps in a scan's surface too shallow for an edge, where a notch hides surface
(:mod:`planning.slits`), and the horizon planner's look into them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from perception import Scan, VisibilityConfig, visibility
from planning import DecisionKind, HorizonConfig, HorizonPlanner, drive
from planning.explored_map import ExploredMap
from planning.slits import SlitBook, _straight, find_slits
from tests.planning.conftest import Scene

VIS = VisibilityConfig(n_bins=1080)
ANGLES = np.linspace(-math.pi, math.pi, 1080, endpoint=False)
#: two overlapping discs: a notch where their outlines meet
PAIR = Scene(discs=[(0.0, 0.0, 0.3), (0.4, 0.0, 0.2)])
#: the upper junction of PAIR's outlines
JUNCTION = np.array([0.2625, math.sqrt(0.3**2 - 0.2625**2)])


def _vis(scene: Scene, origin: tuple[float, float]):
    """A scan with ranges in whole centimetres, as the link carries them."""
    o = np.asarray(origin, dtype=float)
    ranges = np.round(scene.cast(o, ANGLES), 2)
    return visibility(Scan(angles=ANGLES, ranges=ranges, pose=np.array([o[0], o[1], 0.0])), VIS)


def _union_coverage(scene: Scene, emap: ExploredMap) -> float:
    """Share of the union's outline (1 cm samples, none inside another disc) some vantage
    point sees within 2 mm."""
    pts = np.concatenate(scene.boundary_samples(0.01))
    pts = pts[~scene.inside(pts)]
    return float(np.mean(emap.xi(pts) >= -0.002))


def test_a_notch_seen_from_the_side_is_a_slit_that_hides_surface():
    vis = _vis(PAIR, (1.2, 0.5))
    near_notch = [c for c in find_slits(vis, 0.05, 0.3)[0] if np.hypot(*(c.mean(axis=0) - JUNCTION)) < 0.1]
    assert len(near_notch) == 1
    a, b = near_notch[0]
    assert np.hypot(*(b - a)) >= 0.05
    # no edge marks it: no horizon of this scan lies within 10 cm of the junction
    assert all(np.hypot(*(np.asarray(h.near) - JUNCTION)) > 0.1 for h in vis.horizons)
    # and the true outline next to the junction is hidden from here
    t = np.linspace(0.0, 0.6, 60)
    outline = np.column_stack((0.3 * np.cos(t), 0.3 * np.sin(t)))
    outline = outline[(np.hypot(*(outline - JUNCTION).T) < 0.1) & ~PAIR.inside(outline)]
    dist = np.hypot(*(outline - [1.2, 0.5]).T)
    rng = PAIR.cast(np.array([1.2, 0.5]), np.arctan2(outline[:, 1] - 0.5, outline[:, 0] - 1.2))
    assert np.sum(rng < dist - 0.002) >= 3


@pytest.mark.parametrize("origin", [(1.5, 0.0), (0.0, 1.5), (-1.2, -0.8), (0.9, 1.1)])
def test_convex_surface_and_straight_faces_make_no_slit(origin):
    """A lone disc bends towards every vantage point; a square's faces are straight and
    its corners convex: neither has a concave kink (arena corners are the book's concern)."""
    inner = (-1.5, -1.5, 1.5, 1.5)
    for scene in (Scene(discs=[(0.0, 0.0, 0.4)]),
                  Scene(polygons=[np.array([[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]])])):
        slits, _ = find_slits(_vis(scene, origin), 0.05, 0.3)
        mids = slits.mean(axis=1).reshape(-1, 2)
        inside = (mids[:, 0] > inner[0]) & (mids[:, 0] < inner[2]) & (mids[:, 1] > inner[1]) & (mids[:, 1] < inner[3])
        assert not inside.any(), mids[inside]


def test_slits_along_the_arena_walls_are_not_kept_and_a_look_into_the_notch_fills_it():
    emap = ExploredMap(PAIR.domain, 0.05)
    book = SlitBook(0.05, 0.3, lam=0.15, margin_m=0.02, arena=PAIR.domain)
    side = _vis(PAIR, (1.2, 0.5))
    all_found, _ = find_slits(side, 0.05, 0.3)
    # both ends on the arena's walls (|x| or |y| within 2 cm of 2 m)
    on_walls = [c for c in all_found if np.all(np.max(np.abs(c), axis=1) >= 1.98)]
    added = book.add(side, 0)
    assert len(on_walls) >= 1
    assert added == len(all_found) - len(on_walls) == 1
    assert emap.add(side) == 0
    assert book.unfilled(emap).size == added
    i = int(book.unfilled(emap)[0])
    goal = book.goals(i)[0]
    # the first goal stands on the chord's normal, on the vantage point's side, lambda and
    # the margins away from the chord's midpoint
    mid = book.mids[i]
    assert 0.17 <= np.hypot(*(goal - mid)) <= 0.2
    assert (goal - mid) @ (side.origin - mid) > 0
    assert emap.add(_vis(PAIR, tuple(goal))) == 1
    assert book.unfilled(emap).size == 0
    book.look(i)
    assert book.looked[i]


@pytest.mark.parametrize(("scene", "start"), [
    (PAIR, (-1.5, -1.5, 0.0)),
    (Scene(discs=[(0.0, 0.0, 0.35), (0.45, 0.1, 0.2)]), (1.5, -1.5, 0.0)),
    (Scene(discs=[(0.0, 0.0, 0.35), (0.45, 0.1, 0.2)]), (-1.5, -1.5, 0.0)),
])
def test_the_planner_looks_into_a_notch_its_horizons_left_unseen(scene, start):
    got = {}
    for look in (False, True):
        cfg = HorizonConfig(bounds=scene.domain, buffer_m=0.15, visibility=VIS, look_into_slits=look)
        p = HorizonPlanner(1, cfg, np.random.default_rng(0))
        drive(p, scene.sensor(1080), [start])
        surveys = [d for d in p.decisions if d.kind is DecisionKind.SURVEY]
        got[look] = (p.done_reason, _union_coverage(scene, p.explored_map), len(surveys), p.steps[0])
    (end0, cov0, n0, steps0), (end1, cov1, n1, steps1) = got[False], got[True]
    assert end0 == end1 == "finished"
    assert n0 == 0 and n1 == 1
    assert cov0 < 0.99 <= cov1 and cov1 - cov0 >= 0.01, got
    assert steps1 == steps0 + 1


def test_a_chord_that_runs_on_along_a_flat_face_is_told_from_one_leaving_a_curved_one():
    """The flat-face test of :func:`planning.slits.find_slits`: surface beyond the chord's
    end on its line (within 2.5 cm over three chord lengths) is a flat face; an arc of
    0.3 m radius tangent to the chord there leaves the line by 3.7 cm; a piece shorter than
    three chord lengths cannot tell."""
    a, b = np.array([0.0, 0.0]), np.array([0.05, 0.0])
    s = np.linspace(0.01, 0.2, 20)[:, None]
    flat = a - s * [1.0, 0.0] + [0.0, 0.004] * np.sin(40 * s)  # a 4 mm ripple of noise
    r = 0.3
    arc = np.column_stack((-r * np.sin(s[:, 0] / r), r * (1 - np.cos(s[:, 0] / r))))
    assert _straight(a, b, a, flat)
    assert not _straight(a, b, a, arc)
    assert not _straight(a, b, a, flat[:10])  # 0.1 m, under three chord lengths



def _hidden_from(world, origin, pts: np.ndarray) -> np.ndarray:
    """``(k,) bool``: which of ``pts`` on the true outline the ray caster does not reach
    from ``origin`` (within 2 mm)."""
    import worlds

    o = np.asarray(origin, dtype=float)
    rng = worlds.ray_caster(world).cast(o, np.arctan2(pts[:, 1] - o[1], pts[:, 0] - o[0]))
    return rng < np.hypot(*(pts - o).T) - 0.002


@pytest.fixture(scope="module")
def fig5_573(tmp_path_factory):
    """Fig. 5's world of seed 573 explored with the robust estimators (point observer,
    ideal LIDAR, through the link): it ended ``finished`` at 98.8 % of the boundary with
    two notches unseen, where no slit was marked, before the two rules tested below."""
    from fleet.config import OutputConfig, RunConfig
    from fleet.run import run

    out = OutputConfig(out_dir=tmp_path_factory.mktemp("fig5_573"), no_record=True, progress=False)
    return run(RunConfig(world="fig5@573", seed=573, body="point", perception="robust"), out)


@pytest.mark.parametrize(("scan", "notch", "kinks"), [
    # from (1.55, -1.51): the concave turn into the chord is spread over two originators
    # (0.32 and 0.28 rad, each under the 0.3 rad of the test)
    (0, (1.57, -0.56), [True, False]),
    # from (0.33, -0.14): the chord ends at a horizon's occluding point, where no turn can
    # be measured, and is three times as long as its neighbour on the other side
    (2, (-1.055, -0.885), [False, True]),
])
def test_a_notch_behind_a_split_kink_or_next_to_a_horizon_is_a_slit(fig5_573, scan, notch, kinks):
    import worlds

    from tests.planning.conftest import world_boundary_samples

    world = worlds.load_world("fig5@573")
    vis = fig5_573.explored_map.visibilities[scan]
    chords, found = find_slits(vis, 0.05, 0.3)
    at = np.flatnonzero(np.hypot(*(chords.mean(axis=1) - notch).T) < 0.06)
    assert at.size == 1, chords.mean(axis=1)
    assert found[at[0]].tolist() == kinks
    # true outline lies hidden right behind the chord
    a, b = chords[at[0]]
    outline = world_boundary_samples(world, 0.005)
    behind = outline[np.hypot(*(outline - 0.5 * (a + b)).T) < 0.6 * np.hypot(*(b - a))]
    assert np.sum(_hidden_from(world, vis.origin, behind)) >= 4


def test_the_run_that_left_those_notches_unseen_now_looks_into_them(fig5_573):
    assert fig5_573.ended == "finished"
    assert fig5_573.summary["coverage"]["boundary"] >= 0.99
    # two looks more than the 14 steps it took without them (the paper's estimators: 20)
    assert fig5_573.summary["steps"]["total"] <= 20
