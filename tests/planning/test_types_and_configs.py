"""Decision and configuration validation."""

from __future__ import annotations

import numpy as np
import pytest

from planning import BaselineConfig, Decision, DecisionKind, EdgePolicy, HorizonConfig, Mode
from planning.work_config import WorkConfig
from planning.illumination import IlluminationConfig


def test_decision_validates_and_freezes():
    d = Decision(0, [1.0, 2.0], [[0.5, 0.5], [1.0, 2.0]], DecisionKind.BACKTRACK, "r")
    assert d.moves and d.target.tolist() == [1.0, 2.0]
    with pytest.raises(ValueError):
        d.target[0] = 3.0
    with pytest.raises(ValueError, match="end at the target"):
        Decision(0, [1.0, 2.0], [[0.0, 0.0]], DecisionKind.APPROACH, "r")
    with pytest.raises(ValueError, match=r"waypoints\[1\]"):
        Decision(0, [1.0, 2.0], [[0.0, 0.0], [np.nan, 1.0], [1.0, 2.0]], DecisionKind.APPROACH, "r")
    with pytest.raises(ValueError, match="robot"):
        Decision(-1, [1.0, 2.0], [[1.0, 2.0]], DecisionKind.DONE, "r")
    assert not Decision(0, [1, 2], [[1, 2]], DecisionKind.DONE, "r").moves


def test_horizon_config_defaults_and_errors():
    cfg = HorizonConfig(bounds=(0, 0, 4, 4), footprint_radius_m=0.2, clearance_margin_m=0.05)
    assert cfg.lam == pytest.approx(0.25)
    assert cfg.separation == pytest.approx(0.5)
    assert cfg.policy is EdgePolicy.NEAREST and cfg.mode is Mode.CONCURRENT
    assert HorizonConfig(bounds=(0, 0, 4, 4), policy="rightmost").policy is EdgePolicy.RIGHTMOST
    with pytest.raises(ValueError, match="step_cap"):
        HorizonConfig(bounds=(0, 0, 4, 4), step_cap=0)
    with pytest.raises(ValueError, match="buffer_m"):
        HorizonConfig(bounds=(0, 0, 4, 4), buffer_m=-1.0)
    with pytest.raises(ValueError, match="bounds"):
        HorizonConfig(bounds=(0, 0, -4, 4))
    with pytest.raises(ValueError):
        HorizonConfig(bounds=(0, 0, 4, 4), policy="leftmost")
    assert HorizonConfig(bounds=(0, 0, 4, 4), shadow_tol_sigmas=0.0).shadow_tol_sigmas == 0.0
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="HorizonConfig.shadow_tol_sigmas"):
            HorizonConfig(bounds=(0, 0, 4, 4), shadow_tol_sigmas=bad)
        with pytest.raises(ValueError, match="WorkConfig.seal_m"):
            WorkConfig(seal_m=bad)
        with pytest.raises(ValueError, match="HorizonConfig.slit_turn_rad"):
            HorizonConfig(bounds=(0, 0, 4, 4), slit_turn_rad=bad)
    with pytest.raises(ValueError, match="WorkConfig.min_unknown_cells"):
        WorkConfig(min_unknown_cells=0)
    with pytest.raises(ValueError, match="HorizonConfig.work"):
        HorizonConfig(bounds=(0, 0, 4, 4), work=4)  # type: ignore[arg-type]


def test_other_configs_validate():
    with pytest.raises(ValueError, match="step_cap"):
        BaselineConfig(bounds=(0, 0, 1, 1), step_cap=0)
    with pytest.raises(ValueError, match="dt"):
        IlluminationConfig(dt=0.0)
    with pytest.raises(ValueError, match="n_rays"):
        IlluminationConfig(n_rays=4)
