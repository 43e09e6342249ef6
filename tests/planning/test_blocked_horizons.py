"""Horizons are not dropped while a later step could still show what they hide.

Three rules (``planning.edge_book``, ``planning.horizon_planner``): the cast shadow next to a
horizon's far point is seen only when the stretch to the hidden surface seen nearest it is
no deeper in the joint shadow than a bin (seen surface on the far face of a thick wall does
not count); a horizon gone past is listed again when the step's observation leaves a side
unseen; a step that cannot get past its horizon in a straight line goes there by a path.
"""

from __future__ import annotations

import numpy as np
import pytest

from perception import visibility
from planning import DecisionKind, ExploredMap, HorizonConfig, HorizonPlanner
from planning.edge_book import EdgeBook
from planning.horizon_sides import gap_depth, hidden_points, hidden_side_seen
from planning.free_space import segment_samples
from tests.planning.conftest import FAST_VIS, Scene

LAM = 0.15
A = (0.0, -1.5)  # in front of the disc; its east horizon casts a shadow on the wall
BEHIND = (0.5, 1.6)  # behind the wall: sees its far face only
BETWEEN = (0.35, 0.5)  # between disc and wall: sees the shadowed stretch


def _scene() -> Scene:
    wall = np.array([[-1.5, 0.8], [1.5, 0.8], [1.5, 1.2], [-1.5, 1.2]])  # 0.4 m thick
    return Scene(discs=[(0.0, 0.0, 0.3)], polygons=[wall])


def _vis(scene: Scene, xy):
    return visibility(scene.sensor(720)(0, np.array([xy[0], xy[1], 0.0])), FAST_VIS)


def _east(vis):
    """The disc's east horizon seen from ``A``: its far point is on the wall's near face."""
    h = max((h for h in vis.horizons if h.far is not None and abs(h.far[1] - 0.8) < 0.05),
            key=lambda h: h.near[0])
    assert np.hypot(*(np.asarray(h.near) - [0.288, -0.083])) < 0.02
    assert np.hypot(*(np.asarray(h.far) - [0.51, 0.8])) < 0.03
    return h


@pytest.mark.parametrize(("extra", "far_seen"), [((), False), ((BEHIND,), False),
                                                  ((BEHIND, BETWEEN), True)])
def test_far_face_of_a_thick_wall_does_not_see_the_cast_shadow(extra, far_seen):
    scene = _scene()
    m = ExploredMap(scene.domain, 0.1)
    va = _vis(scene, A)
    own = m.add(va)
    for xy in extra:
        m.add(_vis(scene, xy))
    h = _east(va)
    far = np.asarray(h.far, dtype=float)
    pts = m.boundary_near(far, 0.5, exclude=own)
    hidden = hidden_points(va, h, pts, 0.5, 0.02, centre=far)
    book = EdgeBook(m, 0.5, 0.2, 0.02)
    tol = book.gap_tol(va)
    assert tol == pytest.approx(np.radians(1.0) * np.hypot(4.0, 4.0) + 0.02)
    near_pts, seers = m.boundary_near_seen_from(h.near, 0.5, exclude=own)
    _, f_ok = book._sides_seen(va, h, near_pts, pts, seers)
    assert f_ok == far_seen
    if BEHIND in extra:
        # the old test alone (hidden surface within the probe radius) called it seen
        assert hidden_side_seen(va, h, pts, 0.5, 0.02, centre=far)
    if far_seen:
        assert gap_depth(m, far, hidden) < 0.01
    elif extra:
        # the chord from the far point to the far face runs through the wall
        assert gap_depth(m, far, hidden) > tol + 0.1


def _closed_east(scene: Scene, va):
    """``(map, book, edge)``: a map holding ``va`` and a book whose east horizon, listed
    from it, has been gone past once (``max_approaches=2``)."""
    m = ExploredMap(scene.domain, 0.1)
    book = EdgeBook(m, 0.5, 0.2, 0.02, max_approaches=2)
    m.add(va)
    h = _east(va)
    edge = next(e for e in book.ingest(0, va) if np.hypot(*(e.near - np.asarray(h.near))) < 1e-9)
    book.close(edge)
    return m, book, edge


def test_a_horizon_gone_past_is_listed_again_while_a_side_is_unseen():
    scene = _scene()
    va = _vis(scene, A)
    m, book, edge = _closed_east(scene, va)
    m.add(_vis(scene, BEHIND))  # the step "ended" behind the wall: nothing of it seen
    assert book.reopen_if_unseen(edge)
    assert edge.id in book.open and edge.retry and edge.claimed_by is None
    assert not (edge.near_seen and edge.far_seen)
    assert not book.reopen_if_unseen(edge)  # already listed
    # gone past a second time: max_approaches reached, it stays closed whatever is unseen
    book.close(edge)
    assert not book.reopen_if_unseen(edge) and edge.id not in book.open
    # with the stretch between disc and wall seen, a fresh copy is not listed again
    m2, book2, e2 = _closed_east(scene, va)
    m2.add(_vis(scene, BETWEEN))
    assert not book2.reopen_if_unseen(e2)
    assert e2.near_seen and e2.far_seen and e2.id not in book2.open


def test_a_horizon_closed_for_good_and_seen_again_still_hiding_surface_is_left_over():
    scene = _scene()
    va = _vis(scene, A)
    h = _east(va)
    m, book, edge = _closed_east(scene, va)
    book.close(edge)  # gone past max_approaches times
    # its own tests pass (a view saw where the hidden surface starts, say); a new view from
    # a step beside A shows the same horizon with its cast shadow unseen
    edge.near_seen = edge.far_seen = True
    assert book.hidden_left() == []
    vb = _vis(scene, (A[0] + 0.05, A[1]))
    m.add(vb)
    shown = book.ingest(0, vb)
    assert all(np.hypot(*(e.near - np.asarray(h.near))) > 0.2 for e in shown)  # closed for good
    left = book.hidden_left()
    assert len(left) == 1 and left[0].redetected and left[0].vis is vb and not left[0].far_seen
    assert np.hypot(*(left[0].near - np.asarray(h.near))) < 0.2
    # one record per place: a third view from the same place replaces it
    vc = _vis(scene, (A[0] + 0.1, A[1]))
    m.add(vc)
    book.ingest(0, vc)
    assert [e.vis for e in book.hidden_left()] == [vc]
    # once the stretch between disc and wall is seen it is left over no more
    m.add(_vis(scene, BETWEEN))
    assert book.hidden_left() == []


def test_fig4b_tank_robust_sees_the_inner_face_of_the_spiral_tip(tmp_path):
    """The run that said ``finished`` at 98.2 % of the boundary: the tip of the right
    spiral's arm was gone past twice and a third view, which saw its end but not the inner
    face behind it, was not listed."""
    from fleet.config import OutputConfig, RunConfig
    from fleet.run import run

    r = run(RunConfig(world="fig4b", body="tank", perception="robust"),
            OutputConfig(out_dir=tmp_path, no_record=True, progress=False))
    assert r.summary["coverage"]["boundary"] >= 0.99
    assert r.ended == "finished" and r.summary["steps"]["total"] <= 24


def test_routed_pass_ends_past_the_horizon_on_its_free_side_by_a_safe_path():
    scene = _scene()
    p = HorizonPlanner(1, HorizonConfig(bounds=scene.domain, resolution_m=0.1, buffer_m=LAM,
                                        visibility=FAST_VIS), np.random.default_rng(0))
    p.observe(0, scene.sensor(720)(0, np.array([A[0], A[1], 0.0])))
    h = _east(p.explored_map.visibilities[0])
    edge = next(e for e in p.open_edges if np.hypot(*(e.near - np.asarray(h.near))) < 1e-9)
    d = p._routed_pass(0, edge, abs(float(h.curvature)), via="test", why="test")
    assert d is not None and d.kind is DecisionKind.APPROACH
    ray, free = p._grazing_frame(edge)
    assert float(ray @ free) == pytest.approx(0.0, abs=1e-12)
    # the free side is the side away from the disc
    assert float((edge.near - np.array([0.0, 0.0])) @ free) > 0
    off = d.target - edge.near
    assert float(off @ ray) > 0.0  # beyond the occluding point
    assert float(off @ free) >= LAM  # and at least lambda beside it
    assert p._gets_past(edge, d.target) and not p._gets_past(edge, np.asarray(A))
    assert np.array_equal(d.waypoints[-1], d.target)
    assert float(p.explored_map.clearance(d.target)[0]) >= LAM - 1e-9
    legs = np.vstack((np.asarray(A), d.waypoints))
    for a, b in zip(legs[:-1], legs[1:]):
        s = segment_samples(a, b, 0.01)
        assert not scene.inside(s).any()
        assert float(np.min(scene.distance(s))) >= LAM - 0.1  # lambda on the map, within a cell
    assert edge.id not in p.book.open and p._passed[0] == [edge]
    # observing where the pass ends: listed again exactly when a side is still unseen
    p.observe(0, scene.sensor(720)(0, np.array([d.target[0], d.target[1], 0.0])))
    assert (edge.id in p.book.open) == (not (edge.near_seen and edge.far_seen))
    assert p._passed[0] == []
