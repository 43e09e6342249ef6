"""Fuzz: random bytes and random well-formed messages never crash a vehicle or move it unbidden."""

from __future__ import annotations

import math
import struct

import numpy as np

from fleet.link import LinkConfig, SimLink
from fleet.mavlink_profile import RoverMode, mavlink, new_mav
from fleet.vehicle import Vehicle, VehicleConfig
from tests.fleet.conftest_mav import DT_S, FakeBody, command_long, heartbeat, position_target

_INT_RANGES = {
    "uint8_t": (0, 255), "int8_t": (-128, 127), "uint16_t": (0, 65535), "int16_t": (-32768, 32767),
    "uint32_t": (0, 2**32 - 1), "int32_t": (-(2**31), 2**31 - 1),
    "uint64_t": (0, 2**64 - 1), "int64_t": (-(2**63), 2**63 - 1),
}
_SPECIAL_FLOATS = [math.nan, math.inf, -math.inf, 0.0, -0.0, 1e38, -1e38, 1e-45, 15.0, 1.0, 400.0, 176.0]


def _value(rng: np.random.Generator, ftype: str):
    if ftype == "char":
        return bytes(rng.integers(32, 127, size=int(rng.integers(0, 16))).tolist())
    if ftype in ("float", "double"):
        if rng.random() < 0.4:
            return float(_SPECIAL_FLOATS[int(rng.integers(len(_SPECIAL_FLOATS)))])
        return float(struct.unpack("<f", struct.pack("<f", float(rng.normal(0, 1e3))))[0])
    lo, hi = _INT_RANGES[ftype]
    if rng.random() < 0.3:
        return int(rng.choice([lo, hi, 0, 1]))
    return int(rng.integers(lo, hi, endpoint=True, dtype=np.uint64 if lo == 0 else np.int64))


def random_message(rng: np.random.Generator, classes: list) -> mavlink.MAVLink_message:
    cls = classes[int(rng.integers(len(classes)))]
    args = []
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))
    for name, ftype in zip(cls.fieldnames, cls.fieldtypes):
        length = lengths[name]
        if name == "target_system":
            args.append(int(rng.choice([0, 1, 1, 2])))
        elif name == "target_component":
            args.append(int(rng.choice([0, 1, 1, 5])))
        elif length and ftype != "char":
            args.append([_value(rng, ftype) for _ in range(length)])
        else:
            v = _value(rng, ftype)
            if ftype == "char" and length:
                v = v[:length]
            args.append(v)
    msg = cls(*args)
    if cls is mavlink.MAVLink_set_position_target_local_ned_message and rng.random() < 0.5:
        # plausible targets: position masks, coordinates around the arena (some outside)
        msg.type_mask = int(rng.choice([3576, 3580, 3583, 3064, 0]))
        msg.x, msg.y = (float(v) for v in rng.uniform(-8, 8, 2))
        msg.coordinate_frame = int(rng.choice([1, 7, 8, 9, 1, 1]))
    return msg


def _classes(rng):
    everything = [c for c in mavlink.mavlink_map.values()]
    # bias towards what a vehicle handles, so the handlers really see hostile values
    handled = [mavlink.MAVLink_command_long_message, mavlink.MAVLink_command_int_message,
               mavlink.MAVLink_set_mode_message, mavlink.MAVLink_set_position_target_local_ned_message,
               mavlink.MAVLink_param_set_message, mavlink.MAVLink_param_request_read_message,
               mavlink.MAVLink_param_request_list_message, mavlink.MAVLink_heartbeat_message]
    return everything, handled


def test_random_bytes_never_crash_or_move_the_vehicle():
    rng = np.random.default_rng(1234)
    link = SimLink(LinkConfig.ideal(), np.random.default_rng(0))
    body = FakeBody()
    v = Vehicle(1, body, link.vehicle_end(1), VehicleConfig(arena=(-5, -5, 5, 5)))
    end = link.station_end()
    t = 0.0
    for i in range(1500):
        t = round(t + DT_S, 9)
        n = int(rng.integers(0, 300))
        data = rng.integers(0, 256, size=n, dtype=np.uint8).tobytes()
        if i % 3 == 0:  # plenty of MAVLink 2 start bytes so the parser tries to frame them
            data = b"\xfd" + data
        end.send(data)
        link.advance(t)
        body.step(t)
        v.update(t)
    assert body.moves == []
    assert not v.armed and v.mode == RoverMode.HOLD
    c = v.counts()
    assert c["packets_received"] == 0  # random bytes never pass the CRC
    assert c["bad_frames"] > 100


def test_random_well_formed_messages_never_crash_and_only_valid_commands_move_it():
    rng = np.random.default_rng(99)
    everything, handled = _classes(rng)
    link = SimLink(LinkConfig.ideal(), np.random.default_rng(0))
    body = FakeBody()
    arena = (-5.0, -5.0, 5.0, 5.0)
    v = Vehicle(1, body, link.vehicle_end(1), VehicleConfig(arena=arena))
    end = link.station_end()
    enc = new_mav(255, 190)
    t = 0.0
    sent = 0
    packed_fail = 0
    moves_while_armed_guided = 0
    for i in range(2000):
        t = round(t + DT_S, 9)
        pool = handled if rng.random() < 0.6 else everything
        msg = random_message(rng, pool)
        try:
            frame = bytes(msg.pack(enc))
        except Exception:  # a random value pymavlink cannot pack (e.g. a huge char array)
            packed_fail += 1
            continue
        enc.seq = (enc.seq + 1) % 256
        if i % 10 == 0:  # now and then a proper GUIDED + arm, so targets can be followed
            for m in (command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.GUIDED),
                      command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)):
                end.send(bytes(m.pack(enc)))
                enc.seq = (enc.seq + 1) % 256
                sent += 1
        end.send(frame)
        sent += 1
        before = len(body.moves)
        was_ready = v.armed and v.mode == RoverMode.GUIDED
        link.advance(t)
        body.step(t)
        v.update(t)
        if len(body.moves) > before:
            # a move needs a position target that arrived while (or after being made) armed in GUIDED
            assert was_ready or (v.armed and v.mode == RoverMode.GUIDED)
            assert msg.get_type() == "SET_POSITION_TARGET_LOCAL_NED"
            assert msg.target_system in (0, 1) and msg.target_component in (0, 1)
            assert msg.type_mask & 0b111 != 0b111 and msg.type_mask & 0b111111111000 == 0b110111111000
            assert math.isfinite(msg.x) and math.isfinite(msg.y)
            assert msg.coordinate_frame in (1, 7, 8, 9)
            moves_while_armed_guided += 1
    assert sent > 1900
    assert len(body.moves) == v.stats.targets_accepted == moves_while_armed_guided
    assert len(body.moves) >= 5  # the valid commands among the noise did work
    for _, xy in body.moves:
        assert np.all(np.isfinite(xy))
        assert arena[0] <= xy[0] <= arena[2] and arena[1] <= xy[1] <= arena[3]
    assert v.mav.packets_received == sent  # every well-formed message was decoded and handled


def test_fuzzed_vehicle_still_obeys_a_proper_ground_station_afterwards():
    rng = np.random.default_rng(5)
    everything, handled = _classes(rng)
    link = SimLink(LinkConfig.ideal(), np.random.default_rng(0))
    body = FakeBody()
    v = Vehicle(1, body, link.vehicle_end(1), VehicleConfig(arena=(-5, -5, 5, 5)))
    end = link.station_end()
    enc = new_mav(200, 1)  # not the ground station id: cannot feed the failsafe
    t = 0.0
    for _ in range(800):
        t = round(t + DT_S, 9)
        try:
            end.send(bytes(random_message(rng, handled).pack(enc)))
        except Exception:
            pass
        enc.seq = (enc.seq + 1) % 256
        end.send(bytes(rng.integers(0, 256, size=int(rng.integers(0, 40)), dtype=np.uint8).tobytes()))
        link.advance(t)
        body.step(t)
        v.update(t)
    # restore a known state through the normal path and check that it drives
    gcs = new_mav(255, 190)
    for m in (heartbeat(), command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.GUIDED),
              command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1),
              mavlink.MAVLink_param_set_message(1, 1, b"WP_SPEED", 0.5, mavlink.MAV_PARAM_TYPE_REAL32),
              position_target(1, 1.0, 2.0)):
        end.send(bytes(m.pack(gcs)))
        gcs.seq = (gcs.seq + 1) % 256
    t = round(t + DT_S, 9)
    link.advance(t)
    v.update(t)
    assert body.moves and np.allclose(body.moves[-1][1], (2.0, 1.0))
