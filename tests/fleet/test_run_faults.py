"""Whole runs under faults: a lossy, slow, corrupting link, and a robot that dies."""

from __future__ import annotations

from pathlib import Path

import pytest

from fleet.config import LinkFaults, OutputConfig, RunConfig
from fleet.link.endpoint import MavEndpoint
from fleet.run import run
from fleet.vehicle import Vehicle

SEEDS = range(10)


def _out(tmp_path: Path, run_id: str) -> OutputConfig:
    return OutputConfig(no_record=True, out_dir=tmp_path, run_id=run_id)


class FrameWatch:
    """Every frame any endpoint sent, and every decoded message that is not one of them."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.sent: set[bytes] = set()
        self.decoded = 0
        self.foreign: list[str] = []
        send_raw, poll = MavEndpoint.send_raw, MavEndpoint.poll

        def watched_send_raw(ep: MavEndpoint, frame: bytes, t_s: float) -> None:
            self.sent.add(bytes(frame))
            send_raw(ep, frame, t_s)

        def watched_poll(ep: MavEndpoint, t_s: float) -> list:
            msgs = poll(ep, t_s)
            for m in msgs:
                self.decoded += 1
                if bytes(m.get_msgbuf()) not in self.sent:
                    self.foreign.append(m.get_type())
            return msgs

        monkeypatch.setattr(MavEndpoint, "send_raw", watched_send_raw)
        monkeypatch.setattr(MavEndpoint, "poll", watched_poll)


def test_fig7_completes_over_a_bad_radio_in_ten_of_ten_seeds(tmp_path: Path,
                                                             monkeypatch: pytest.MonkeyPatch) -> None:
    faults = LinkFaults(loss=0.2, latency_s=0.2, corrupt=0.01)
    perfect = run(RunConfig(world="fig7"), _out(tmp_path, "perfect")).summary
    watch = FrameWatch(monkeypatch)
    steps, corrupted, bad_frames = [], 0, 0
    for seed in SEEDS:
        watch.sent.clear()
        s = run(RunConfig(world="fig7", seed=seed, link=faults), _out(tmp_path, f"s{seed}")).summary
        assert s["ended"] == "finished", (seed, s["ended"])
        assert s["coverage"]["boundary"] >= 0.8, seed
        steps.append(s["steps"]["total"])
        channels = s["link"]["channels"].values()
        corrupted += sum(c["downlink"]["corrupted"] for c in channels)
        bad_frames += s["link"]["station"]["bad_frames"]
    # the faults were really there, the CRC caught the damaged telemetry, and no message
    # either side decoded differed by a bit from a frame that was sent
    assert corrupted > 0 and bad_frames > 0
    assert watch.decoded > 10_000 and watch.foreign == []
    # in every seed the bad radio costs under 20 % more vantage steps than the perfect link
    # (a station that observes only once the fleet is at rest where it was sent sees the
    # same world whatever the link did to the timing)
    assert max(steps) <= 1.2 * perfect["steps"]["total"], (steps, perfect["steps"])


def test_a_robot_that_dies_mid_run_leaves_the_other_to_finish(tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    update = Vehicle.update

    def dies_at_half_a_second(self: Vehicle, t_s: float) -> None:
        if self.sysid == 2 and t_s > 0.5:
            return  # robot 1's autopilot is gone: no heartbeat, no telemetry, no commands
        update(self, t_s)

    monkeypatch.setattr(Vehicle, "update", dies_at_half_a_second)
    s = run(RunConfig(world="fig7", link=LinkFaults(latency_s=0.05)), _out(tmp_path, "dies")).summary
    assert s["ended"] == "finished"
    assert s["link"]["station"]["robots_lost"] == 1
    assert any("lost" in e["text"] for e in s["events"] if e["text"].startswith("robot 1"))
    assert s["steps"]["per_robot"][0] > s["steps"]["per_robot"][1]
    assert s["coverage"]["boundary"] >= 0.9
