"""Exploration planners: explored map, Algorithm 1 and 2, baselines, target finding.

Pure: it sees only scans, visibility and poses, never ground truth.
"""

from planning.baseline_config import BaselineConfig
from planning.config import HorizonConfig
from planning.drive import DriveResult, drive
from planning.explored_map import ExploredMap
from planning.frontier import FrontierPlanner
from planning.horizon_planner import HorizonPlanner
from planning.illumination import IlluminationConfig, IlluminationResult, optimise_path
from planning.optimal_path import SightPath, optimal_sight_path
from planning.protocol import Planner
from planning.random_walk import RandomWalkPlanner
from planning.target_finder import TargetFinder
from planning.teammates import TeammateBodies
from planning.types import Decision, DecisionKind, EdgePolicy, Mode, StopRule

__all__ = [
    "BaselineConfig",
    "FrontierPlanner",
    "RandomWalkPlanner",
    "StopRule",
    "Decision",
    "DecisionKind",
    "DriveResult",
    "EdgePolicy",
    "ExploredMap",
    "HorizonConfig",
    "HorizonPlanner",
    "IlluminationConfig",
    "IlluminationResult",
    "SightPath",
    "TargetFinder",
    "TeammateBodies",
    "optimal_sight_path",
    "optimise_path",
    "Mode",
    "Planner",
    "drive",
]
