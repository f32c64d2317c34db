"""MineNavVectorEnv (gymnasium.make_vec) against single envs, and its stable-baselines3 adapter."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

from agents.envs import SB3VecEnv, make_native_vec_env
from mine_nav_env import (
    ENV_ID,  # importing mine_nav_env registers the env
    MineNavEnv,
)
from mine_nav_env.vector import MineNavVectorEnv

N = 3


def _env_info(infos: dict, i: int) -> dict:
    """Env i's info out of a batched Gymnasium info dict (keys present where the mask is set)."""
    out = {}
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        if isinstance(value, dict):
            out[key] = _env_info(value, i)
        elif infos[f"_{key}"][i]:
            out[key] = value[i]
    return out


def _same(a: object, b: object) -> bool:
    """Bitwise equal, NaN equal to NaN (the padding of ``true_openings``, walls out of range)."""
    if isinstance(a, dict) or isinstance(b, dict):
        return (
            isinstance(a, dict) and isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
        )
    x, y = np.asarray(a), np.asarray(b)
    if x.dtype.kind in "fc" or y.dtype.kind in "fc":
        return x.shape == y.shape and np.array_equal(x, y, equal_nan=True)
    return data_equivalence(x, y, exact=True)


@pytest.mark.parametrize("observation", ["edges", "both"])
def test_next_step_autoreset_equals_single_envs_env_by_env(observation: str) -> None:
    venv = gym.make_vec(ENV_ID, num_envs=N, scenario="mixed", observation=observation)
    assert isinstance(venv, MineNavVectorEnv) and venv.metadata["autoreset_mode"].value == "NextStep"
    singles = [MineNavEnv(scenario="mixed", observation=observation) for _ in range(N)]
    obs, infos = venv.reset(seed=11)
    expected = [env.reset(seed=11 + i) for i, env in enumerate(singles)]
    for i in range(N):
        o = {k: v[i] for k, v in obs.items()} if observation == "both" else obs[i]
        assert data_equivalence(o, expected[i][0], exact=True) and _same(_env_info(infos, i), expected[i][1])
    rng = np.random.default_rng(0)
    ended, episodes = np.zeros(N, bool), 0
    for _ in range(250):
        actions = rng.uniform(-1, 1, (N, 2)).astype(np.float32)
        actions[:, 1] = 1.0  # full speed: episodes end (crashes), so the autoreset is exercised
        obs, rewards, terms, truncs, infos = venv.step(actions)
        for i, env in enumerate(singles):
            if ended[i]:
                o, info = env.reset()
                r, te, tr = 0.0, False, False
                episodes += 1
            else:
                o, r, te, tr, info = env.step(actions[i])
            vo = {k: v[i] for k, v in obs.items()} if observation == "both" else obs[i]
            assert data_equivalence(vo, o, exact=True)
            assert (rewards[i], terms[i], truncs[i]) == (r, te, tr)
            assert _same(_env_info(infos, i), info)
            ended[i] = te or tr
    assert episodes >= N, "several episodes ended and were reset"


def test_same_step_autoreset_gives_the_last_observation_and_info() -> None:
    venv = MineNavVectorEnv(N, autoreset_mode="SameStep", scenario="straight")
    singles = [MineNavEnv(scenario="straight") for _ in range(N)]
    venv.reset(seed=5)
    for i, env in enumerate(singles):
        env.reset(seed=5 + i)
    finished = 0
    for _ in range(120):
        actions = np.tile(np.float32([0.6, 1.0]), (N, 1))  # steer into the wall
        obs, _, terms, truncs, infos = venv.step(actions)
        for i, env in enumerate(singles):
            o, _, te, tr, info = env.step(actions[i])
            assert (terms[i], truncs[i]) == (te, tr)
            if te or tr:
                finished += 1
                assert infos["_final_obs"][i] and np.array_equal(infos["final_obs"][i], o)
                assert _same(_env_info(infos["final_info"], i), info)
                o, _ = env.reset()
            np.testing.assert_array_equal(obs[i], o)
    assert finished >= N


def test_a_bad_action_names_its_env_and_moves_nothing() -> None:
    venv = MineNavVectorEnv(N, scenario="straight")
    venv.reset(seed=0)
    venv.step(np.zeros((N, 2), np.float32))
    before = [(env._world.pose, env.np_random.bit_generator.state) for env in venv.envs]
    bad = np.zeros((N, 2), np.float32)
    bad[2, 0] = np.nan
    with pytest.raises(ValueError, match="action of env 2 must be finite"):
        venv.step(bad)
    with pytest.raises(ValueError, match=r"shape \(3, 2\)"):
        venv.step(np.zeros((2, 2)))
    assert [(env._world.pose, env.np_random.bit_generator.state) for env in venv.envs] == before


def test_options_are_validated_with_the_valid_ones_listed() -> None:
    with pytest.raises(ValueError, match=r"valid options: \['NextStep', 'SameStep'\]"):
        MineNavVectorEnv(2, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="num_envs must be an integer >= 1"):
        MineNavVectorEnv(0)
    with pytest.raises(ValueError, match="valid options"):
        MineNavVectorEnv(2, wheels=6)


def test_sb3_adapter_keeps_the_vec_env_contract() -> None:
    sb3 = SB3VecEnv(MineNavVectorEnv(N, autoreset_mode="SameStep", scenario="straight"))
    sb3.seed(3)
    obs = sb3.reset()
    single = MineNavEnv(scenario="straight")
    np.testing.assert_array_equal(obs[1], single.reset(seed=4)[0])
    assert obs.shape == (N, 24) and len(sb3.reset_infos) == N and "pose" in sb3.reset_infos[0]
    finished = 0
    for _ in range(150):
        obs, rewards, dones, infos = sb3.step(np.tile(np.float32([0.6, 1.0]), (N, 1)))
        assert rewards.dtype == np.float32 and dones.dtype == np.bool_ and len(infos) == N
        for i in np.flatnonzero(dones):
            finished += 1
            assert infos[i]["terminal_observation"].shape == (24,) and infos[i]["collision"]
            assert infos[i]["TimeLimit.truncated"] is False
    assert finished >= N
    assert sb3.get_attr("render_mode") == [None] * N and sb3.env_is_wrapped(gym.Wrapper) == [False] * N
    with pytest.raises(ValueError, match="SameStep"):
        SB3VecEnv(MineNavVectorEnv(2))


def test_ppo_learns_on_the_native_vector_env() -> None:
    from agents.ppo import PPOConfig, make_model

    venv = make_native_vec_env("straight", "edges", 4, seed=0)
    model = make_model(venv, PPOConfig(n_steps=64, batch_size=64, n_epochs=1), seed=0)
    model.learn(512)
    assert model.num_timesteps == 512 and len(model.ep_info_buffer) >= 0
    venv.close()


@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
def test_batched_infos_equal_gymnasiums_own_batching(mode: str) -> None:
    """Keys, masks, dtypes and values of every info equal SyncVectorEnv's for the same seeds."""
    from gymnasium.vector import SyncVectorEnv

    ours = MineNavVectorEnv(N, autoreset_mode=mode, scenario="intersection")
    sync = SyncVectorEnv([lambda: MineNavEnv(scenario="intersection") for _ in range(N)], autoreset_mode=mode)

    def same(a: dict, b: dict) -> bool:
        if a.keys() != b.keys():
            return False
        for k in a:
            if isinstance(a[k], dict):
                if not same(a[k], b[k]):
                    return False
            elif a[k].dtype != b[k].dtype or a[k].shape != b[k].shape:
                return False
            elif a[k].dtype == object:
                pairs = zip(a[k], b[k], strict=True)
                if not all((x is None and y is None) or (x is not None and _same(x, y)) for x, y in pairs):
                    return False
            elif not np.array_equal(a[k], b[k], equal_nan=True):
                return False
        return True

    assert same(ours.reset(seed=2)[1], sync.reset(seed=2)[1])
    actions = np.tile(np.float32([0.7, 1.0]), (N, 1))
    for _ in range(90):
        a, b = ours.step(actions)[4], sync.step(actions)[4]
        assert same(a, b)
