"""The Gymnasium environment: API checks, determinism, and the run it drives.

The environment runs the testbed's own run machinery, so the horizon planner driven
through it must stop where ``fleet run`` stops; rewards must add up to what the run's
summary measured; targets it cannot reach are replaced by reachable ones.
"""

from __future__ import annotations

import math
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import fleet.gym
from fleet.gym import ENV_ID, PlannerAgent
from fleet.run import OutputConfig, run


def _make(**kw):
    return gymnasium.make(ENV_ID, **kw).unwrapped


@pytest.mark.parametrize("kw", [dict(world="fig6"),
                                dict(action="horizon", map_px=32)],
                         ids=["fig6-target", "fig5-generated-horizon-map"])
def test_check_env_passes(kw):
    env = gymnasium.make(ENV_ID, render_mode="rgb_array", **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any checker warning fails the test
        check_env(env.unwrapped)
    env.close()


def _rollout(env, seed, steps):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs]
    for _ in range(steps):
        obs, reward, term, trunc, info = env.step(env.action_space.sample())
        out.append((obs, reward, term, trunc, info["steps"]))
        if term or trunc:
            break
    return out


def _same(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and np.array_equal(a, b)
    return a == b


def test_one_seed_gives_identical_episodes_side_by_side_and_after_a_reset():
    one, two = _make(map_px=16), _make(map_px=16)  # generated fig5 worlds
    first = _rollout(one, 11, 3)
    assert len(first) == 4
    assert _same(first, _rollout(two, 11, 3))  # two copies side by side
    assert _same(first[0], one.reset(seed=11)[0])  # the same env reset again
    other = one.reset(seed=12)[0]
    assert not np.array_equal(other["rho"], first[0]["rho"])  # another world
    one.close()
    two.close()


@pytest.mark.parametrize(("world", "seed", "end"), [("fig6", 5, "finished"),
                                                    (None, 0, "finished"),
                                                    (None, 1, "finished")],
                         ids=["fig6", "fig5-generated-seed0", "fig5-generated-seed1"])
def test_horizon_planner_through_the_env_gives_the_vantage_points_of_fleet_run(world, seed, end,
                                                                             tmp_path):
    """fig6: two robots, done in two steps; the generated worlds of reset seeds 0 and 1:
    one robot, 19 and 16 moves (paths and frontier steps included: the planner's own paths
    go with its actions; on seed 0 the environment once ended a move before the horizon
    planner, see ``fleet.gym.planner_agent``)."""
    env = _make(world=world, max_steps=40)
    env.reset(seed=seed)
    agent = PlannerAgent(env, "horizon")
    agent.reset()
    rewards, paths, new, moved = [], [], [], []
    while True:
        _, reward, term, trunc, info = env.step(agent.act())
        rewards.append(reward)
        paths.append(info["path_length_m"])
        new.append(info["new_boundary_m"])
        moved.append(bool(info["moved"].any()))
        if term or trunc:
            break
    assert term and not trunc and info["end_reason"] == end
    episode = env.core.episode.result.summary
    alone = run(env.core.config.replace(planner="horizon"),
                OutputConfig(out_dir=tmp_path, no_record=True, progress=False)).summary
    assert alone["ended"] == end
    assert episode["vantage_points"] == alone["vantage_points"]
    # one step per move, and a last one where the agent holds the fleet if the
    # environment's planner was not done when ours was
    assert sum(moved) == max(alone["steps"]["per_robot"]) - 1 and all(moved[:-1])
    # in teleport the path the reward charges is the path the bodies went, to the
    # millimetre a chassis settles after being set down (sim.fleet_body's docstring)
    assert sum(paths) == pytest.approx(alone["path_length_m"]["total"], abs=2e-3 * len(paths))
    assert np.allclose(rewards, np.array(new) - 0.1 * np.array(paths), atol=1e-12)
    assert info["boundary_coverage"] == pytest.approx(alone["coverage"]["boundary"], abs=1e-12)
    env.close()


def test_a_target_inside_an_obstacle_sends_the_robot_to_the_nearest_reachable_point():
    env = _make(world="fig6")  # disc of radius 0.6 m at (0, 0.5); robots below it
    obs, _ = env.reset(seed=0)
    start = obs["pose"][:, :2].astype(float)
    action = start.copy()
    action[0] = (0.0, 0.5)  # robot 0 to the disc's centre; robot 1 holds
    obs, _, term, _, info = env.step(action)
    assert not term and info["moved"].tolist() == [True, False]
    assert np.array_equal(obs["pose"][1, :2], start[1].astype(np.float32))
    end = obs["pose"][0, :2].astype(float)
    centre_gap = math.dist(end, (0.0, 0.5)) - 0.6
    assert 0.15 <= centre_gap <= 0.35  # outside the disc by the footprint, yet close to it
    assert math.dist(end, (0.0, 0.5)) < math.dist(start[0], (0.0, 0.5))
    env.close()


def test_holding_every_robot_ends_the_episode():
    env = _make(world="fig6")
    obs, info0 = env.reset(seed=0)
    obs, reward, term, trunc, info = env.step(obs["pose"][:, :2].astype(float))
    # work was left (fig6 from the starts): the agent stopped the fleet
    assert term and not trunc and info["end_reason"] == "no move to reachable work"
    assert reward == 0.0 and info["steps"].tolist() == info0["steps"].tolist() == [1, 1]
    with pytest.raises(RuntimeError, match="reset"):
        env.step(obs["pose"][:, :2].astype(float))
    env.close()


def test_horizon_action_goes_past_the_chosen_horizon():
    env = _make(world="fig6", action="horizon", max_horizons=4)
    obs, _ = env.reset(seed=0)
    # fig6: robot 0's two horizons are seen by robot 1 too, so only robot 1 lists them
    assert obs["horizon_mask"].sum(axis=1).tolist() == [0, 2]
    near = obs["horizons"][1, 0].astype(float)
    obs, _, _, _, info = env.step(np.array([0, 0]))  # robot 0 has no horizon 0: it holds
    assert info["moved"].tolist() == [False, True]
    assert math.dist(obs["pose"][1, :2], near) < 0.6  # beside the occluding point
    env.close()


def test_render_shows_the_map_the_obstacle_and_the_robots():
    env = gymnasium.make(ENV_ID, world="fig6", render_mode="rgb_array").unwrapped
    obs, _ = env.reset(seed=0)
    img = env.render()
    scale = 4 / 0.05  # pixels per metre
    assert img.shape == (320, 320, 3) and img.dtype == np.uint8

    def pixel(x, y):
        return img[int((2.0 - y) * scale), int((x + 2.0) * scale)].astype(int)

    red, green, blue = pixel(0.0, 0.5)  # the disc's centre: unseen, tinted red
    assert red > green + 40 and red > blue + 40
    x, y = obs["pose"][0, :2]
    assert pixel(x + 0.1, y).tolist() == [31, 119, 180]  # robot 0's disc
    assert pixel(1.5, -1.5).tolist() == [225, 225, 225]  # seen free space
    env.close()


def test_physics_motion_drives_the_tanks_to_the_targets():
    env = _make(world="fig6", motion="physics")
    obs, _ = env.reset(seed=0)
    action = obs["pose"][:, :2].astype(float)
    action[1] = (0.6, -1.5)  # robot 1 drives 0.6 m east; robot 0 holds
    obs, _, _, _, info = env.step(action)
    assert env.core.config.motion.value == "physics"
    assert info["moved"].tolist() == [False, True]
    assert math.dist(obs["pose"][1, :2], (0.6, -1.5)) < 0.15  # the station's arrival tolerance
    assert 0.55 < info["path_length_m"] < 0.8
    env.close()


def test_pettingzoo_parallel_api():
    from pettingzoo.test import parallel_api_test

    for kw in (dict(), dict(action="horizon", map_px=16)):
        env = fleet.gym.parallel_env(world="fig6", max_steps=4, **kw)
        parallel_api_test(env, num_cycles=10)
        assert env.possible_agents == ["robot_0", "robot_1"]
        env.close()


def test_bad_settings_and_actions_are_one_line_errors():
    with pytest.raises(ValueError, match="action must be one of target, horizon"):
        _make(world="fig6", action="joystick")
    with pytest.raises(ValueError, match="record=True writes recordings into out_dir"):
        _make(world="fig6", record=True)
    env = _make(world="fig6")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"a TARGET action is \(2, 2\) finite metres"):
        env.step(np.array([[np.nan, 0.0], [0.0, 0.0]]))
    env.close()
