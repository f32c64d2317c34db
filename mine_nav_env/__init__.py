"""mine-nav's simulator: an articulated loader in mine roadways, its lidar, and the ``MineNav`` env.

``import mine_nav_env`` registers ``MineNav-v5`` (the newest, ``ENV_ID``) and ``-v0`` to ``-v4`` with
Gymnasium; ``gymnasium.make_vec(ENV_ID, num_envs=N)`` gives ``MineNavVectorEnv`` (N loaders in
this process). The versions are described in ``MineNavEnv``'s docstring.
"""

from gymnasium.envs.registration import register, registry

from .config import (
    LATEST_VERSION,
    VERSIONS,
    EnvConfig,
    ObservationMode,
    RewardConfig,
    StartNoise,
    Steering,
    TaskConfig,
    env_id,
)
from .env import MineNavEnv
from .observation import BRANCH_LAYOUT, EDGE_BRANCH_LAYOUT, EDGE_LAYOUT, STATE_LAYOUT, edge_layout
from .sim.dxf import PlanConfig, PlanError, read_plan
from .sim.generator import FAMILIES, Family, RoadwayConfig, generate
from .sim.lidar import LidarConfig, LidarPreset
from .sim.scenario import Branch, Command, Junction, Mouth, Roughness, Scenario, ScenarioError
from .sim.scenario_io import load_scenario, save_scenario, scenario_from_dict
from .sim.vehicle import VehicleConfig
from .sim.world import PhysicsConfig

ENV_ID = env_id(LATEST_VERSION)
"""The newest env version's Gymnasium ID."""

for _version in VERSIONS:
    if env_id(_version) not in registry:
        register(
            id=env_id(_version),
            entry_point="mine_nav_env.env:MineNavEnv",
            vector_entry_point="mine_nav_env.vector:MineNavVectorEnv",
            kwargs={"version": _version},
        )

__all__ = [
    "BRANCH_LAYOUT",
    "EDGE_BRANCH_LAYOUT",
    "EDGE_LAYOUT",
    "ENV_ID",
    "FAMILIES",
    "STATE_LAYOUT",
    "Branch",
    "Command",
    "EnvConfig",
    "Family",
    "Junction",
    "LidarConfig",
    "LidarPreset",
    "MineNavEnv",
    "Mouth",
    "ObservationMode",
    "PhysicsConfig",
    "PlanConfig",
    "PlanError",
    "RewardConfig",
    "RoadwayConfig",
    "Roughness",
    "Scenario",
    "ScenarioError",
    "StartNoise",
    "Steering",
    "TaskConfig",
    "VehicleConfig",
    "edge_layout",
    "generate",
    "load_scenario",
    "read_plan",
    "save_scenario",
    "scenario_from_dict",
]
