"""SimLink: faults happen at the configured rates, corruption never decodes, order and bandwidth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fleet.link import ChannelConfig, LinkConfig, SimLink
from fleet.mavlink_profile import mavlink, new_mav


def _frames(n: int) -> list[bytes]:
    mav = new_mav(1, 1)
    out = []
    for i in range(n):
        msg = mavlink.MAVLink_attitude_message(i, 0.1 * (i % 7), -0.2, 1.0 + i * 1e-3, 0.0, 0.0, 0.5)
        out.append(bytes(msg.pack(mav)))
        mav.seq = (mav.seq + 1) % 256
    return out


def _pump(link: SimLink, frames: list[bytes], rate_hz: float, *, drain_s: float = 2.0):
    """Send frames from vehicle 1 at ``rate_hz``; return (received bytes with arrival times)."""
    v, s = link.vehicle_end(1), link.station_end()
    chunks = []
    dt = 1.0 / rate_hz
    t = 0.0
    for f in frames:
        link.advance(t)
        v.send(f)
        data = s.recv()
        if data:
            chunks.append((t, data))
        t = round(t + dt, 9)
    end = t + drain_s
    while t < end:
        link.advance(t)
        data = s.recv()
        if data:
            chunks.append((t, data))
        t = round(t + dt, 9)
    return chunks


def test_lossy_corrupting_link_never_decodes_a_corrupted_packet_and_matches_its_rates():
    n = 6000
    cfg = ChannelConfig(latency_s=0.2, jitter_s=0.02, loss=0.2, corrupt=0.01)
    link = SimLink(LinkConfig(downlink=cfg), np.random.default_rng(7))
    frames = _frames(n)
    originals = set(frames)
    chunks = _pump(link, frames, 100.0)
    parser = new_mav(255, 190)
    good = bad_content = bad_frames = 0
    for _, data in chunks:
        for m in parser.parse_buffer(data) or []:
            kind = m.get_type()
            if kind == "BAD_DATA":
                bad_frames += 1
            elif kind.startswith("UNKNOWN"):
                continue
            elif bytes(m.get_msgbuf()) in originals:
                good += 1
            else:
                bad_content += 1
    st = link.stats()[1]["downlink"]
    assert st.sent == n
    assert st.corrupted > 20  # corruption really happened (about 1% of the 80% delivered)
    assert bad_content == 0
    # every corrupted packet is refused; a few damaged length bytes also take a neighbour
    assert st.delivered - 3 * st.corrupted <= good <= st.delivered - st.corrupted
    assert bad_frames > 0
    # loss: binomial(6000, 0.2): sd = 31 packets; allow 4 sd
    assert abs(st.lost - 0.2 * n) < 4 * math.sqrt(n * 0.2 * 0.8)
    # corruption among the delivered: binomial(4800, 0.01), sd about 7
    delivered = n - st.lost
    assert abs(st.corrupted - 0.01 * delivered) < 4 * math.sqrt(delivered * 0.01 * 0.99)
    # latency 0.2 s plus uniform [0, 20 ms] jitter (FIFO can only add a little)
    assert 0.2 + 0.009 < st.mean_latency_s < 0.2 + 0.013
    assert st.in_flight == 0 and st.duplicated == 0


def test_delivery_keeps_send_order_and_latency_window_without_reordering():
    link = SimLink(LinkConfig(downlink=ChannelConfig(latency_s=0.1, jitter_s=0.05)), np.random.default_rng(1))
    frames = _frames(500)
    chunks = _pump(link, frames, 200.0)
    parser = new_mav(255, 190)
    stamps = [m.time_boot_ms for _, d in chunks for m in parser.parse_buffer(d) or []]
    assert stamps == list(range(500))
    # arrival (quantised to the 5 ms loop) within [latency, latency + jitter + one step]
    arrivals = []
    parser = new_mav(255, 190)
    for t, d in chunks:
        for m in parser.parse_buffer(d) or []:
            arrivals.append(t - m.time_boot_ms / 200.0)
    arrivals = np.array(arrivals)
    assert arrivals.min() >= 0.1 - 1e-9
    assert arrivals.max() <= 0.1 + 0.05 + 0.005 + 1e-9


def test_reordering_and_duplication_rates():
    n = 4000
    cfg = ChannelConfig(latency_s=0.01, reorder=0.1, reorder_delay_s=0.05, duplicate=0.05)
    link = SimLink(LinkConfig(downlink=cfg), np.random.default_rng(3))
    chunks = _pump(link, _frames(n), 100.0)
    parser = new_mav(255, 190)
    stamps = [m.time_boot_ms for _, d in chunks for m in parser.parse_buffer(d) or []]
    st = link.stats()[1]["downlink"]
    assert abs(st.reordered - 0.1 * n) < 4 * math.sqrt(n * 0.1 * 0.9)
    assert abs(st.duplicated - 0.05 * n) < 4 * math.sqrt(n * 0.05 * 0.95)
    assert len(stamps) == n + st.duplicated
    assert sorted(set(stamps)) == list(range(n))
    inversions = sum(1 for a, b in zip(stamps, stamps[1:]) if b < a)
    # a datagram held 50 ms at 100 Hz is overtaken by about 5 others: one inversion each
    assert 0.5 * st.reordered <= inversions <= st.reordered + 1


def test_gilbert_elliott_bursts_have_the_configured_mean_loss_and_length():
    n = 20000
    cfg = ChannelConfig(burst_enter=0.02, burst_exit=0.25, burst_loss=1.0)
    link = SimLink(LinkConfig(downlink=cfg), np.random.default_rng(11))
    v = link.vehicle_end(1)
    s = link.station_end()
    got = []
    for i in range(n):
        link.advance(i * 0.01)
        v.send(i.to_bytes(4, "big"))
        data = s.recv()
        got.extend(int.from_bytes(data[k:k + 4], "big") for k in range(0, len(data), 4))
    link.advance(n * 0.01)
    data = s.recv()
    got.extend(int.from_bytes(data[k:k + 4], "big") for k in range(0, len(data), 4))
    lost = np.ones(n, bool)
    lost[got] = False
    expected = cfg.mean_loss  # 0.02 / 0.27 = 7.4 %
    assert abs(lost.mean() - expected) < 0.015
    # mean length of loss runs is 1 / burst_exit = 4 datagrams (independent loss: ~1.08)
    edges = np.diff(np.concatenate(([0], lost.astype(int), [0])))
    runs = np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)
    assert 3.3 < runs.mean() < 4.7


def test_bandwidth_cap_queues_then_drops_what_does_not_fit():
    # 57600 baud = 5760 B/s; offer 100 B datagrams at 100 Hz (10 kB/s) for 20 s
    cfg = ChannelConfig(latency_s=0.05, baud=57600.0, queue_bytes=1000)
    link = SimLink(LinkConfig(downlink=cfg), np.random.default_rng(0))
    v, s = link.vehicle_end(1), link.station_end()
    sent_at = {}
    lat = []
    for i in range(2000):
        t = i * 0.01
        link.advance(t)
        payload = i.to_bytes(4, "big") + bytes(96)
        sent_at[i] = t
        v.send(payload)
        data = s.recv()
        lat.extend(t - sent_at[int.from_bytes(data[k:k + 4], "big")] for k in range(0, len(data), 100))
    st = link.stats()[1]["downlink"]
    rate = st.bytes_delivered / 20.0
    assert 5760 * 0.97 < rate <= 5760 * 1.001  # the radio is full, never faster than the cap
    assert abs(st.dropped / st.sent - (1 - 5760 / 10000)) < 0.03
    # the queue holds at most 1000 B: worst wait 1000/5760 s + air time + latency + loop step
    assert max(lat) <= 1000 / 5760 + 100 / 5760 + 0.05 + 0.01 + 1e-9
    assert st.lost == 0


def test_under_the_cap_nothing_is_dropped_and_airtime_adds_latency():
    cfg = ChannelConfig(baud=57600.0)
    link = SimLink(LinkConfig(downlink=cfg), np.random.default_rng(0))
    v, s = link.vehicle_end(1), link.station_end()
    link.advance(0.0)
    v.send(bytes(576))  # 0.1 s of air time
    link.advance(0.099)
    assert s.recv() == b""
    link.advance(0.1 + 1e-9)
    assert len(s.recv()) == 576
    assert link.stats()[1]["downlink"].dropped == 0


def test_same_seed_same_faults_and_independent_of_vehicle_order():
    cfg = LinkConfig.symmetric(latency_s=0.01, jitter_s=0.01, loss=0.3, corrupt=0.1)

    def run(order):
        link = SimLink(cfg, np.random.default_rng(42))
        ends = {k: link.vehicle_end(k) for k in order}
        out = {k: [] for k in order}
        for i in range(300):
            link.advance(i * 0.01)
            for k in sorted(order):
                ends[k].send(bytes([k, i % 256]) * 8)
            out_s = link.station_end().recv()
            out[order[0]].append(out_s)
        return link.stats_dict()

    a = run([1, 2, 3])
    b = run([1, 2, 3])
    c = run([3, 2, 1])
    assert a == b
    for k in ("1", "2", "3"):
        assert a[k] == c[k]


def test_station_bytes_reach_every_vehicle_through_its_own_faults():
    link = SimLink(LinkConfig(uplink=ChannelConfig(loss=0.5)), np.random.default_rng(5))
    ends = [link.vehicle_end(k) for k in (1, 2)]
    for i in range(1000):
        link.advance(i * 0.01)
        link.station_end().send(bytes([1]))
    link.advance(20.0)
    got = [len(e.recv()) for e in ends]
    assert all(abs(g - 500) < 4 * math.sqrt(250) for g in got)
    assert got[0] != got[1]  # independent draws


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"loss": 1.5}, "loss"), ({"latency_s": -1.0}, "latency_s"), ({"baud": 0.0}, "baud"),
     ({"corrupt_bits": 0}, "corrupt_bits"), ({"duplicate": float("nan")}, "duplicate")],
)
def test_bad_channel_config_names_the_field(kwargs, name):
    with pytest.raises(ValueError, match=f"ChannelConfig.{name}"):
        ChannelConfig(**kwargs)


def test_time_cannot_go_backwards():
    link = SimLink(LinkConfig(), np.random.default_rng(0))
    link.advance(1.0)
    with pytest.raises(ValueError, match="backwards"):
        link.advance(0.5)


def test_heavy_corruption_is_still_never_decoded():
    n = 5000
    cfg = ChannelConfig(corrupt=0.3, corrupt_bits=3)
    link = SimLink(LinkConfig(downlink=cfg), np.random.default_rng(99))
    frames = _frames(n)
    originals = set(frames)
    parser = new_mav(255, 190)
    decoded = [m for _, d in _pump(link, frames, 100.0) for m in parser.parse_buffer(d) or []]
    valid = [m for m in decoded if m.get_type() == "ATTITUDE"]
    others = {m.get_type() for m in decoded if m.get_type() != "ATTITUDE"}
    assert link.stats()[1]["downlink"].corrupted > 1300
    assert all(bytes(m.get_msgbuf()) in originals for m in valid)
    assert others <= {"BAD_DATA"} | {t for t in others if t.startswith("UNKNOWN")}


def test_one_vehicles_telemetry_fits_a_57600_baud_radio():
    # 10 Hz poses and 2 Hz 720-beam scans (10 OBSTACLE_DISTANCE messages each) stay under
    # the radio's 5760 bytes/s, so nothing is dropped, only queued behind scan bursts
    from fleet.station import Phase
    from tests.fleet.conftest_mav import FakeBody, Rig, ScriptedPlanner

    planner = ScriptedPlanner({0: [(1.0, 0.0), (1.0, 1.0)]})
    rig = Rig([FakeBody(n_beams=720)], planner, link_config=LinkConfig.symmetric(latency_s=0.02, baud=57600.0))
    assert rig.run_until(lambda: planner.done and rig.station.robots[1].phase == Phase.READY, 30.0)
    down = rig.link.stats()[1]["downlink"]
    assert down.dropped == 0 and down.lost == 0
    assert 0.6 * 5760 < down.bytes_sent / rig.t_s < 5760
    assert down.mean_latency_s > 0.02 + 0.05  # queueing behind 1.8 kB scan bursts
    assert rig.station.stats()["scans_incomplete"] == 0
