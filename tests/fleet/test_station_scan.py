"""Scans through OBSTACLE_DISTANCE and back, poses from telemetry, incomplete scans discarded."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fleet.mavlink_profile import (
    DISTANCE_UNKNOWN,
    SECTORS_PER_MESSAGE,
    mavlink,
    messages_to_sectors,
    new_mav,
    scan_to_messages,
)
from fleet.station import PoseSample, ScanSample, TelemetryDecoder
from perception.scan import Scan


def _wire(msgs, sysid=3):
    """Pack and parse, so the test sees what a receiver decodes (float32 fields and all)."""
    enc, dec = new_mav(sysid, 1), new_mav(255, 190)
    out = []
    for m in msgs:
        out.extend(dec.parse_buffer(bytes(m.pack(enc))) or [])
        enc.seq = (enc.seq + 1) % 256
    return out


def _pose_msgs(t_s, x, y, yaw):
    ms = int(round(t_s * 1000))
    return [mavlink.MAVLink_local_position_ned_message(ms, y, x, 0, 0, 0, 0),
            mavlink.MAVLink_attitude_message(ms, 0, 0, math.pi / 2 - yaw, 0, 0, 0)]


@pytest.mark.parametrize("n_beams", [60, 360, 720, 1440])
def test_scan_round_trip_within_quantisation_and_angles_exact(n_beams):
    rng = np.random.default_rng(n_beams)
    a = -np.pi + np.arange(n_beams) * 2 * np.pi / n_beams
    r = rng.uniform(0.15, 11.9, n_beams)
    r[rng.random(n_beams) < 0.1] = np.inf
    scan = Scan(a, r, np.array([1.5, -2.0, 0.3]), t_s=12.345678, max_range_m=12.0, min_range_m=0.15)
    msgs = scan_to_messages(scan)
    assert len(msgs) == math.ceil(n_beams / SECTORS_PER_MESSAGE)
    dec = TelemetryDecoder()
    for m in _wire(_pose_msgs(12.345678, 1.5, -2.0, 0.3)):
        dec.feed(m)
    wire = _wire(msgs)
    rng.shuffle(wire)  # any arrival order
    out = [s for m in wire for s in dec.feed(m)]
    assert len(out) == 1 and isinstance(out[0], ScanSample)
    got = out[0].scan
    assert out[0].sysid == 3
    assert got.n_beams == n_beams
    assert np.max(np.abs(got.angles - a)) < 1e-6
    assert np.array_equal(np.isinf(got.ranges), np.isinf(r))
    hit = np.isfinite(r)
    assert np.max(np.abs(got.ranges[hit] - r[hit])) <= 0.005 + 1e-9  # 1 cm steps, rounded
    assert got.t_s == pytest.approx(12.345678, abs=1e-6)
    assert got.max_range_m == 12.0 and got.min_range_m == 0.15
    assert got.pose == pytest.approx([1.5, -2.0, 0.3], abs=1e-5)
    assert dec.counts()["scans_complete"] == 1


def test_angle_convention_clockwise_body_frame():
    # one short return straight to the left (CCW +90 deg): clockwise FRD angle -90 deg
    a = -np.pi + np.arange(72) * 2 * np.pi / 72
    r = np.full(72, np.inf)
    left = int(np.argmin(np.abs(a - np.pi / 2)))
    r[left] = 1.234
    (msg,) = scan_to_messages(Scan(a, r, np.zeros(3), max_range_m=5.0))
    assert msg.frame == mavlink.MAV_FRAME_BODY_FRD and msg.increment_f == 5.0
    k = [i for i, d in enumerate(msg.distances) if d < 500]
    assert k and len(k) == 1
    cw = msg.angle_offset + k[0] * msg.increment_f
    assert (cw + 180) % 360 - 180 == pytest.approx(-90.0)
    assert msg.distances[k[0]] == 123
    assert msg.max_distance == 500 and sum(d == 501 for d in msg.distances) == 71


def test_incomplete_scans_are_discarded_and_counted():
    a = -np.pi + np.arange(360) * 2 * np.pi / 360
    dec = TelemetryDecoder()
    for m in _wire(_pose_msgs(1.0, 0, 0, 0) + _pose_msgs(2.0, 0, 0, 0) + _pose_msgs(3.0, 0, 0, 0)):
        dec.feed(m)
    s1 = _wire(scan_to_messages(Scan(a, np.full(360, 2.0), np.zeros(3), t_s=1.0, max_range_m=8)))
    s2 = _wire(scan_to_messages(Scan(a, np.full(360, 3.0), np.zeros(3), t_s=2.0, max_range_m=8)))
    s3 = _wire(scan_to_messages(Scan(a, np.full(360, 4.0), np.zeros(3), t_s=3.0, max_range_m=8)))
    out = []
    for m in s1[:2] + s1[3:]:  # message 2 of scan 1 lost
        out += dec.feed(m)
    for m in s2 + s2[:1]:  # scan 2 complete, then a duplicate
        out += dec.feed(m)
    for m in s3[1:] + s1[2:3]:  # scan 3 misses its first message; a late part of scan 1
        out += dec.feed(m)
    scans = [o.scan for o in out if isinstance(o, ScanSample)]
    assert [s.t_s for s in scans] == [2.0]
    assert np.allclose(scans[0].ranges, 3.0)
    c = dec.counts()
    assert c["scans_complete"] == 1 and c["scans_incomplete"] == 1
    assert c["scan_messages_late"] == 2  # the duplicate of scan 2 and the late part of scan 1
    # scan 3 is discarded once the newer scan 4 completes
    s4 = _wire(scan_to_messages(Scan(a, np.full(360, 5.0), np.zeros(3), t_s=3.0005, max_range_m=8)))
    out = [o for m in s4 for o in dec.feed(m)]
    assert [o.scan.t_s for o in out] == [3.0005]
    assert dec.counts()["scans_incomplete"] == 2 and dec.open_scans(3) == 0


def test_a_scan_sent_again_fills_in_the_messages_lost_the_first_time():
    a = -np.pi + np.arange(720) * 2 * np.pi / 720
    dec = TelemetryDecoder()
    for m in _wire(_pose_msgs(1.0, 0, 0, 0)):
        dec.feed(m)
    first = _wire(scan_to_messages(Scan(a, np.full(720, 2.0), np.zeros(3), t_s=1.0, max_range_m=8)))
    again = _wire(scan_to_messages(Scan(a, np.full(720, 2.0), np.zeros(3), t_s=1.0, max_range_m=8)))
    assert len(first) == 10
    out = [o for m in first[::2] for o in dec.feed(m)]  # the odd messages are lost
    assert out == [] and dec.open_scans(3) == 1
    out = [o for m in again[1::4] for o in dec.feed(m)]  # some of them arrive the next time
    assert out == []
    out = [o for m in again[3::4] for o in dec.feed(m)]  # and the rest
    assert len(out) == 1 and np.allclose(out[0].scan.ranges, 2.0) and out[0].scan.n_beams == 720
    # too many partial scans at once: the oldest is given up
    for k in range(4):
        dec.feed(_wire(scan_to_messages(Scan(a, np.ones(720), np.zeros(3), t_s=2.0 + k, max_range_m=8)))[0])
    assert dec.open_scans(3) == 3 and dec.counts()["scans_incomplete"] == 1


def test_poses_from_local_position_and_attitude():
    dec = TelemetryDecoder()
    lp = mavlink.MAVLink_local_position_ned_message(1500, 4.0, -1.0, 0.0, 0.3, 0.4, 0.0)
    att = mavlink.MAVLink_attitude_message(1500, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2)
    samples = [s for m in _wire([lp, att]) for s in dec.feed(m)]
    assert isinstance(samples[-1], PoseSample)
    p = samples[-1]
    assert (p.x, p.y, p.t_s) == pytest.approx((-1.0, 4.0, 1.5))
    assert p.yaw == pytest.approx(math.pi / 2)  # heading north
    assert (p.vx, p.vy, p.omega) == pytest.approx((0.4, 0.3, -0.2))


def test_limited_field_of_view_fills_unknown_sectors():
    inc = 2 * np.pi / 360
    a = np.arange(-45, 45) * inc  # 90 beams in front
    msgs = scan_to_messages(Scan(a, np.full(90, 1.0), np.zeros(3), max_range_m=3.0))
    assert len(msgs) == 5  # a whole turn of sectors
    assert sum(d == DISTANCE_UNKNOWN for m in msgs for d in m.distances) == 5 * 72 - 90
    back = messages_to_sectors(_wire(msgs))
    assert back.angles.shape == (90,) and np.max(np.abs(back.angles - a)) < 1e-6


def test_unencodable_scans_are_refused_with_the_reason():
    with pytest.raises(ValueError, match="equally spaced"):
        scan_to_messages(Scan(np.array([0.0, 0.1, 0.3]), np.ones(3), np.zeros(3)))
    with pytest.raises(ValueError, match="divide 360"):
        scan_to_messages(Scan(np.arange(10) * np.radians(7.0), np.ones(10), np.zeros(3)))
