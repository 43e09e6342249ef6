"""RunConfig validation and its TOML round trip."""

from __future__ import annotations

import math

import pytest

from fleet.config import (
    LidarPreset,
    LinkFaults,
    Mode,
    Motion,
    PlannerKind,
    Policy,
    RunConfig,
    config_from_toml,
    config_to_toml,
    load_config,
)


def test_defaults_are_the_documented_ones():
    c = RunConfig()
    assert (c.world, c.robots, c.seed) == ("fig7", None, 0)
    assert c.mode is Mode.CONCURRENT and c.motion is Motion.TELEPORT
    assert c.planner is PlannerKind.HORIZON and c.policy is Policy.NEAREST
    assert c.lidar is LidarPreset.IDEAL and c.link.perfect


def test_strings_become_enums():
    c = RunConfig(mode="sequential", motion="PHYSICS", planner="random", policy="max_curvature")
    assert c.mode is Mode.SEQUENTIAL and c.motion is Motion.PHYSICS
    assert c.planner is PlannerKind.RANDOM and c.policy is Policy.MAX_CURVATURE


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"robots": 0}, "robots"),
        ({"robots": 255}, "robots"),
        ({"robots": 2.5}, "robots must be an integer"),
        ({"seed": -1}, "seed"),
        ({"mode": "parallel"}, "mode must be one of concurrent, sequential"),
        ({"max_steps": 0}, "max_steps"),
        ({"max_sim_time_s": 0.0}, "max_sim_time"),
        ({"max_sim_time_s": math.nan}, "max_sim_time"),
        ({"world": ""}, "world"),
        ({"origin": (95.0, 0.0, 0.0)}, "origin latitude"),
        ({"origin": (0.0, 0.0)}, "origin must be three numbers"),
    ],
)
def test_bad_values_name_the_field(kwargs, words):
    with pytest.raises(ValueError, match=words):
        RunConfig(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"loss": 1.0}, r"loss must be in \[0, 1\)"),
        ({"loss": -0.1}, "loss"),
        ({"corrupt": 1.5}, "corrupt"),
        ({"latency_s": -1.0}, "latency"),
        ({"jitter_s": "a"}, "jitter must be a number"),
        ({"bandwidth_bps": 0.0}, "bandwidth"),
    ],
)
def test_bad_link_faults(kwargs, words):
    with pytest.raises(ValueError, match=words):
        LinkFaults(**kwargs)


def test_toml_round_trip_is_exact(tmp_path):
    c = RunConfig(world="some dir/w \"q\".toml", robots=3, seed=12345, mode="sequential",
                  motion="physics", planner="frontier", policy="rightmost", lidar="rplidar",
                  link=LinkFaults(loss=0.125, latency_s=0.05, jitter_s=1e-3, corrupt=0.01,
                                  bandwidth_bps=57600.0),
                  max_steps=7, max_sim_time_s=123.5, origin=(48.2082, 16.3738, 190.5))
    text = config_to_toml(c, comment="a\nb")
    assert text.startswith("# a\n# b\n[run]\n")
    assert config_from_toml(text) == c
    path = tmp_path / "config.toml"
    path.write_text(text)
    assert load_config(path) == c


def test_toml_leaves_out_none_and_reads_it_back_as_default():
    text = config_to_toml(RunConfig())
    assert "robots" not in text and "bandwidth_bps" not in text
    assert config_from_toml(text) == RunConfig()


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("[run]\nrobots = 0\n", "cfg.toml: run: robots"),
        ("[run]\nfoo = 1\n", r"cfg.toml: run.foo: unknown key"),
        ("[run.link]\nloss = 2.0\n", r"cfg.toml: run.link: loss"),
        ("[run]\nseed = \n", "cfg.toml: not valid TOML"),
        ("[other]\n", r"cfg.toml: missing \[run\]"),
    ],
)
def test_bad_toml_names_file_and_key(text, words):
    with pytest.raises(ValueError, match=words):
        config_from_toml(text, source="cfg.toml")


def test_missing_config_file_is_a_value_error(tmp_path):
    with pytest.raises(ValueError, match="cannot read config"):
        load_config(tmp_path / "nope.toml")
