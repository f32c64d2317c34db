"""mine-nav's simulator: an articulated loader in mine roadways, its lidar, and ``MineNav-v0``.

``import mine_nav_env`` registers ``MineNav-v0`` with Gymnasium; ``gymnasium.make_vec("MineNav-v0",
num_envs=N)`` gives ``MineNavVectorEnv`` (N loaders in this process).
"""

from gymnasium.envs.registration import register, registry

from .config import EnvConfig, ObservationMode, RewardConfig, TaskConfig
from .env import MineNavEnv
from .observation import EDGE_LAYOUT
from .sim.lidar import LidarConfig, LidarPreset
from .sim.roadways import (
    FAMILIES,
    Branch,
    Command,
    Family,
    Junction,
    Mouth,
    RoadwayConfig,
    Roughness,
    Scenario,
    ScenarioError,
    generate,
    load_scenario,
    save_scenario,
    scenario_from_dict,
)
from .sim.vehicle import VehicleConfig
from .sim.world import PhysicsConfig

if "MineNav-v0" not in registry:
    register(
        id="MineNav-v0",
        entry_point="mine_nav_env.env:MineNavEnv",
        vector_entry_point="mine_nav_env.vector:MineNavVectorEnv",
    )

__all__ = [
    "EDGE_LAYOUT",
    "FAMILIES",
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
    "RewardConfig",
    "RoadwayConfig",
    "Roughness",
    "Scenario",
    "ScenarioError",
    "TaskConfig",
    "VehicleConfig",
    "generate",
    "load_scenario",
    "save_scenario",
    "scenario_from_dict",
]
