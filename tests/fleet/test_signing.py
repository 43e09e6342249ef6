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
    def __init__(self) -> None:
        self.link = SimLink(LinkConfig.ideal(), np.random.default_rng(0))
        self.body = FakeBody()
        self.vehicle = Vehicle(1, self.body, self.link.vehicle_end(1),
                               VehicleConfig(signing=SigningConfig(KEY)))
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
    sender.signing.timestamp = 10_000_000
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
