"""MAVLink 2 signing: key files, and unsigned / wrongly signed / replayed packets refused and counted."""

from __future__ import annotations

import os

import numpy as np
import pytest

from fleet.link import LinkConfig, SimLink
from fleet.mavlink_profile import RoverMode, mavlink
from fleet.signing import SigningConfig, load_key, write_key
from fleet.station import Phase, StationConfig
from fleet.vehicle import Vehicle, VehicleConfig
from tests.fleet.conftest_mav import DT_S, FakeBody, Gcs, Rig, ScriptedPlanner, command_long, heartbeat

KEY = bytes(range(32))
OTHER = bytes(range(1, 33))


def test_key_file_permissions_and_format(tmp_path):
    p = write_key(tmp_path / "fleet.key", KEY)
    assert os.stat(p).st_mode & 0o777 == 0o600
    assert load_key(p) == KEY
    hexfile = tmp_path / "hex.key"
    hexfile.write_text(KEY.hex() + "\n")
    os.chmod(hexfile, 0o600)
    assert load_key(hexfile) == KEY
    os.chmod(p, 0o644)
    with pytest.raises(ValueError, match="group or others"):
        load_key(p)
    os.chmod(p, 0o640)
    with pytest.raises(ValueError, match="chmod 600"):
        load_key(p)
    short = tmp_path / "short.key"
    short.write_bytes(b"abc")
    os.chmod(short, 0o600)
    with pytest.raises(ValueError, match="32 raw bytes"):
        load_key(short)
    with pytest.raises(ValueError, match="32 bytes"):
        SigningConfig(b"x" * 31)


class SignedBench:
    def __init__(self, signing: SigningConfig | None = None) -> None:
        self.link = SimLink(LinkConfig.ideal(), np.random.default_rng(0))
        self.body = FakeBody()
        self.vehicle = Vehicle(1, self.body, self.link.vehicle_end(1),
                               VehicleConfig(signing=signing or SigningConfig(KEY)))
        self.end = self.link.station_end()
        self.t = 0.0

    def step(self, seconds: float, gcs: Gcs | None = None) -> None:
        end = self.t + seconds - 1e-9
        while self.t < end:
            self.t = round(self.t + DT_S, 9)
            self.link.advance(self.t)
            self.body.step(self.t)
            self.vehicle.update(self.t)
            if gcs is not None:
                gcs.poll(self.t)


def test_vehicle_drops_and_counts_unsigned_wrongly_signed_and_replayed_commands():
    b = SignedBench()
    good = Gcs(b.end, signing=SigningConfig(KEY))
    arm = command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    guided = command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.GUIDED)
    b.step(0.5, good)
    # unsigned
    unsigned = Gcs(b.end)
    unsigned.send(arm, b.t)
    unsigned.send(heartbeat(), b.t)
    b.step(0.2, good)
    # signed with another key
    forged = Gcs(b.end, signing=SigningConfig(OTHER))
    forged.send(arm, b.t)
    b.step(0.2, good)
    assert not b.vehicle.armed
    assert good.of_type("COMMAND_ACK") == []
    assert b.vehicle.last_gcs_heartbeat_s is None  # the unsigned heartbeat did not count either
    # the right key works
    frame = good.send(guided, b.t)
    b.step(0.2, good)
    assert b.vehicle.mode == RoverMode.GUIDED
    assert [m.result for m in good.of_type("COMMAND_ACK")] == [mavlink.MAV_RESULT_ACCEPTED]
    # replaying the captured signed frame (and an older one) is refused
    b.vehicle.mode = RoverMode.HOLD
    b.end.send(frame)
    b.step(0.2, good)
    assert b.vehicle.mode == RoverMode.HOLD
    assert len(good.of_type("COMMAND_ACK")) == 1
    c = b.vehicle.mav.check.counts()
    assert c == {"accepted": 1, "unsigned": 2, "bad_signature": 1, "replayed": 1}
    assert b.vehicle.counts()["signing_replayed"] == 1
    # telemetry the vehicle sends is signed, and good verifies it
    assert good.ep.check.counts()["accepted"] > 0
    assert good.ep.check.counts()["unsigned"] == good.ep.check.counts()["bad_signature"] == 0
    # the refusal count is reported in SYS_STATUS.errors_comm
    b.step(1.0, good)
    assert good.of_type("SYS_STATUS")[-1].errors_comm == 4


def test_station_drops_unsigned_and_forged_telemetry():
    cfg = StationConfig(n_robots=1, signing=SigningConfig(KEY), discovery_timeout_s=1.0)
    planner = ScriptedPlanner({0: [(1.0, 0.0)]})
    rig = Rig([FakeBody()], planner, station_config=cfg)  # the vehicle does not sign
    rig.run_until(lambda: False, 3.0)
    c = rig.station.mav.check.counts()
    assert c["accepted"] == 0 and c["unsigned"] > 50
    assert planner.observed == [] and rig.bodies[0].moves == []
    assert rig.station.robots == {}  # never heard (validly): nothing to plan with
    # a vehicle signing with another key: refused as bad signatures
    rig = Rig([FakeBody()], ScriptedPlanner({0: [(1.0, 0.0)]}), station_config=cfg,
              vehicle_config=VehicleConfig(signing=SigningConfig(OTHER)))
    rig.run_until(lambda: False, 3.0)
    c = rig.station.mav.check.counts()
    assert c["accepted"] == 0 and c["unsigned"] == 0 and c["bad_signature"] > 50
    assert rig.station.robots == {} and rig.bodies[0].moves == []


def test_signed_fleet_runs_end_to_end():
    sc = SigningConfig(KEY)
    planner = ScriptedPlanner({0: [(1.0, 0.0)]})
    rig = Rig([FakeBody()], planner, vehicle_config=VehicleConfig(arena=(-5, -5, 5, 5), signing=sc),
              station_config=StationConfig(n_robots=1, signing=sc))
    assert rig.run_until(lambda: planner.done and rig.station.robots[1].phase == Phase.READY, 10.0)
    assert rig.bodies[0].x == pytest.approx(1.0)
    v = rig.vehicles[0].mav.check.counts()
    s = rig.station.mav.check.counts()
    assert v["unsigned"] == v["bad_signature"] == v["replayed"] == 0 and v["accepted"] > 5
    assert s["unsigned"] == s["bad_signature"] == s["replayed"] == 0 and s["accepted"] > 50


def test_signatures_interoperate_with_pymavlinks_own_signing():
    from fleet.mavlink_profile import new_mav

    b = SignedBench()
    end = b.end
    b.step(1.0)
    raw = end.recv()
    b.step(1.0)
    raw += end.recv()
    # pymavlink's parser with the key verifies the vehicle's signatures itself
    theirs = new_mav(255, 190)
    theirs.signing.secret_key = KEY
    msgs = [m for m in theirs.parse_buffer(raw) or [] if m.get_type() != "BAD_DATA"]
    assert len(msgs) > 20 and all(m._signed for m in msgs)
    assert theirs.signing.goodsig_count == len(msgs) and theirs.signing.badsig_count == 0
    # and a pymavlink sender with setup-style signing is accepted by the vehicle
    sender = new_mav(255, 190)
    sender.signing.secret_key = KEY
    sender.signing.sign_outgoing = True
    sender.signing.timestamp = SigningConfig(KEY).now_ticks()  # the spec's clock
    end.send(bytes(command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1).pack(sender)))
    b.step(0.1)
    assert b.vehicle.armed


def test_station_drops_replayed_telemetry():
    sc = SigningConfig(KEY)
    planner = ScriptedPlanner({0: []})
    rig = Rig([FakeBody()], planner, vehicle_config=VehicleConfig(arena=(-5, -5, 5, 5), signing=sc),
              station_config=StationConfig(n_robots=1, signing=sc))
    end = rig.link.vehicle_end(1)
    captured: list[bytes] = []
    original = end.send
    end.send = lambda data: (captured.append(bytes(data)), original(data))[1]  # type: ignore[method-assign]
    rig.run_until(lambda: False, 2.0)
    before = rig.station.mav.check.counts()
    assert before["replayed"] == 0 and before["accepted"] == len(captured)
    for frame in captured[:10]:  # an eavesdropper sends recorded telemetry again
        original(frame)
    rig.step(1)
    after = rig.station.mav.check.counts()
    assert after["replayed"] == 10
    assert after["unsigned"] == after["bad_signature"] == 0


class FakeClock:
    """Seconds since 1970 that a test moves by hand."""

    def __init__(self, t: float = 1.7e9) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t


def _stamp(frame: bytes) -> int:
    return int.from_bytes(frame[-12:-6], "little")


def test_timestamps_count_10_us_from_2015_strictly_increasing_and_above_a_restart():
    from fleet.link.endpoint import MavEndpoint

    clock = FakeClock(1_420_070_400 + 3600.0)  # one hour into 2015
    cfg = SigningConfig(KEY, clock=clock)
    link = SimLink(LinkConfig.ideal(), np.random.default_rng(0))
    ep = MavEndpoint(link.station_end(), 255, 190, signing=cfg)
    stamps = [_stamp(ep.pack(heartbeat(), 0.0)) for _ in range(5)]
    assert stamps[0] == 3600 * 100_000
    assert stamps == list(range(stamps[0], stamps[0] + 5))  # the clock stood still: +1 each
    clock.t += 0.5
    assert _stamp(ep.pack(heartbeat(), 0.0)) == 3600.5 * 100_000
    # a restarted process (a new endpoint, sim time from 0 again) goes on from the clock
    clock.t += 0.1
    again = MavEndpoint(link.station_end(), 255, 190, signing=cfg)
    assert _stamp(again.pack(heartbeat(), 0.0)) > max(stamps) + 50_000


def test_a_new_stream_is_refused_when_signed_before_the_receiver_started_or_a_minute_behind():
    from fleet.link.endpoint import MavEndpoint
    from fleet.signing import SignatureCheck

    clock = FakeClock()
    cfg = SigningConfig(KEY, clock=clock)
    link = SimLink(LinkConfig.ideal(), np.random.default_rng(0))
    gcs = MavEndpoint(link.station_end(), 255, 190, signing=cfg)
    old = gcs.pack(heartbeat(), 0.0)
    clock.t += 2.0
    check = SignatureCheck(cfg)  # a receiver started after ``old`` was signed
    assert check.verify(old, 255, 190) == "replayed"
    fresh = gcs.pack(heartbeat(), 0.0)
    assert check.verify(fresh, 255, 190) is None
    assert check.verify(fresh, 255, 190) == "replayed"  # the same packet twice
    # a stream whose clock is more than a minute behind the receiver's own
    late = MavEndpoint(link.station_end(), 250, 190, signing=SigningConfig(KEY, clock=FakeClock(clock.t - 61)))
    early_check = SignatureCheck(cfg, start_ticks=0)
    assert early_check.verify(late.pack(heartbeat(), 0.0), 250, 190) == "replayed"
    assert check.counts() == {"accepted": 1, "unsigned": 0, "bad_signature": 0, "replayed": 2}


def test_a_vehicle_restarted_with_the_same_key_refuses_what_was_captured_before():
    """The replay of issue 20 in one process: signed GUIDED, ARM and target packets
    captured in a session, replayed to the vehicle restarted: refused and counted; the
    real station is not locked out."""
    clock = FakeClock()
    cfg = SigningConfig(KEY, clock=clock)
    b = SignedBench(cfg)
    good = Gcs(b.end, signing=cfg)
    captured = [good.send(heartbeat(), b.t),
                good.send(command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.GUIDED), b.t),
                good.send(command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1), b.t)]
    b.step(0.2, good)
    assert b.vehicle.armed and b.vehicle.mode == RoverMode.GUIDED
    clock.t += 30.0  # the vehicle restarts half a minute later
    b = SignedBench(cfg)
    for frame in captured:
        b.end.send(frame)
    b.step(0.5)
    assert not b.vehicle.armed and b.vehicle.mode == RoverMode.HOLD
    assert b.vehicle.last_gcs_heartbeat_s is None
    assert b.vehicle.counts()["signing_replayed"] == 3
    # the station itself, signing from the clock, is heard at once
    good = Gcs(b.end, signing=cfg)
    good.send(command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1), b.t)
    b.step(0.2, good)
    assert b.vehicle.armed
