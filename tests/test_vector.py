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


@pytest.mark.parametrize(("observation", "workers"), [("edges", 1), ("both", 1), ("edges", 2)])
def test_next_step_autoreset_equals_single_envs_env_by_env(observation: str, workers: int) -> None:
    venv = gym.make_vec(ENV_ID, num_envs=N, scenario="mixed", observation=observation, workers=workers)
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
    venv.close()


@pytest.mark.parametrize("workers", [1, 3])
def test_same_step_autoreset_gives_the_last_observation_and_info(workers: int) -> None:
    venv = MineNavVectorEnv(N, workers=workers, autoreset_mode="SameStep", scenario="straight")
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
    venv.close()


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


def test_workers_reach_every_env_and_hand_back_their_errors() -> None:
    venv = MineNavVectorEnv(4, workers=2, scenario="straight")
    reference = MineNavVectorEnv(4, scenario="straight")
    assert len(venv.envs) == 2  # the first block; the other two live in the worker
    assert data_equivalence(venv.reset(seed=0)[0], reference.reset(seed=0)[0], exact=True)
    venv.set_attr("tag", [10, 11, 12, 13])
    assert venv.get_attr("tag") == (10, 11, 12, 13) and venv.call_envs([3, 0], "get_wrapper_attr", "tag") == [13, 10]
    assert venv.get_attr("observation_space")[3] == venv.single_observation_space
    bad = np.full((4, 2), 0.5, np.float32)
    bad[3, 1] = np.inf
    with pytest.raises(ValueError, match="action of env 3 must be finite"):
        venv.step(bad)
    with pytest.raises(ValueError, match="neither a family"):  # raised in the worker, handed back
        venv.reset(seed=0, options=[None, None, None, {"scenario": "nowhere"}])
    venv.reset(seed=0)
    actions = np.full((4, 2), 0.5, np.float32)
    for _ in range(5):  # nothing moved on the bad calls, and the pipes are still in step
        assert data_equivalence(venv.step(actions)[:4], reference.step(actions)[:4], exact=True)
    venv.close()
    assert venv.closed and not any(b._process.is_alive() for b in venv._blocks[1:])


def test_options_are_validated_with_the_valid_ones_listed() -> None:
    with pytest.raises(ValueError, match=r"valid options: \['NextStep', 'SameStep'\]"):
        MineNavVectorEnv(2, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="num_envs must be an integer >= 1"):
        MineNavVectorEnv(0)
    with pytest.raises(ValueError, match=r"workers must be an integer in \[1, num_envs=2\]"):
        MineNavVectorEnv(2, workers=3)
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


def test_ppo_runs_on_the_native_vector_env_split_over_two_processes() -> None:
    from agents.ppo import PPOConfig, make_model

    venv = make_native_vec_env("straight", "edges", 4, seed=0, workers=2)
    model = make_model(venv, PPOConfig(n_steps=64, batch_size=64, n_epochs=1), seed=0)
    model.learn(512)
    assert model.num_timesteps == 512 and len(model.ep_info_buffer) > 0, "episodes ended and were counted"
    venv.close()


@pytest.mark.slow
def test_ppo_on_the_native_vector_env_improves_return_on_straight_for_every_seed() -> None:
    """Three seeds, 16,384 steps each: the deterministic policy's return on four fixed episodes
    rose by 79-106 in development (from -10 to -2 before training); the margin asked is 40."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.ppo import PPOConfig, make_model

    def score(model: PPO, venv: VecNormalize, held_out: VecNormalize) -> float:
        held_out.obs_rms = venv.obs_rms
        held_out.seed(100)  # the same four episodes before and after
        return evaluate_policy(model, held_out, n_eval_episodes=4, deterministic=True)[0]

    torch.set_num_threads(1)
    for seed in range(3):
        venv = VecNormalize(make_native_vec_env("straight", "edges", 8, seed=seed))
        held_out = VecNormalize(
            make_native_vec_env("straight", "edges", 1, seed=100), training=False, norm_reward=False
        )
        model = make_model(venv, PPOConfig(n_steps=128, batch_size=256, n_epochs=5, learning_rate=3e-4), seed=seed)
        before = score(model, venv, held_out)
        model.learn(16_384)
        assert score(model, venv, held_out) > before + 40, f"seed {seed}: no clear improvement"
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


def test_training_options_of_the_vector_env_are_checked(tmp_path) -> None:
    from agents.ppo import train
    from mine_nav_tools.training import parse

    with pytest.raises(ValueError, match=r"valid options: \['native', 'subprocess', 'in_process'\]"):
        train(out_dir=tmp_path, vec_env="threads")
    with pytest.raises(SystemExit):
        parse(["--policy", "scratch", "--workers", "5", "--n-envs", "4"])
    args = parse(["--policy", "scratch", "--n-envs", "8", "--workers", "2"])
    assert (args.vec_env, args.workers, args.n_envs) == (None, 2, 8)


def test_the_native_vector_env_carries_the_training_wrappers() -> None:
    from agents.envs import TrainingWrappers, make_env_fn
    from agents.residual import PIDResidual, ResidualConfig

    wrappers = TrainingWrappers(oracle_look_ahead=3.0, residual=ResidualConfig())
    venv = make_native_vec_env("turn", "edges", 2, seed=4, workers=2, wrappers=wrappers)
    single = make_env_fn("turn", "edges", 0, 0, wrappers)()
    obs = venv.reset()
    reference, info = single.reset(seed=5)  # env 1, in the worker
    np.testing.assert_array_equal(obs[1], reference)
    assert venv.observation_space == single.observation_space
    assert venv.env_is_wrapped(PIDResidual) == [True, True]
    assert venv.unwrapped.reset_infos[1]["oracle_action"].tolist() == info["oracle_action"].tolist()
    action = np.float32([[0.1, 0.0], [0.1, 0.0]])
    for _ in range(5):
        obs, *_ = venv.step(action)
        reference, *_ = single.step(action[1])
    np.testing.assert_array_equal(obs[1], reference)
    venv.close()


def test_a_cnn_scan_policy_trains_saves_and_drives(tmp_path) -> None:
    from agents.policy import load_policy
    from agents.ppo import PPOConfig, train

    cfg = PPOConfig(n_steps=64, batch_size=64, n_epochs=1, encoder="cnn")
    final = train(
        observation="scan", scenario="straight", total_timesteps=256, n_envs=2, out_dir=tmp_path,
        eval_freq=10**9, progress_bar=False, config=cfg,
    )  # fmt: skip
    policy = load_policy(final)
    assert type(policy.model.policy.features_extractor).__name__ == "ScanCNN"
    env = MineNavEnv(scenario="straight", observation="scan")
    obs, _ = env.reset(seed=0)
    driver = policy.driver()
    driver.reset()
    action = driver.act(obs)
    assert action.shape == (2,) and np.isfinite(action).all()
    with pytest.raises(ValueError, match="at least 32 ranges"):
        train(observation="edges", total_timesteps=64, n_envs=1, out_dir=tmp_path / "e", config=cfg, progress_bar=False)
    with pytest.raises(ValueError, match=r"encoder.*valid options: \['mlp', 'cnn'\]"):
        PPOConfig(encoder="transformer")


def test_the_cnn_passes_the_scan_state_by_the_convolutions() -> None:
    import torch

    from agents.encoders import ScanCNN
    from agents.ppo import Encoder, PPOConfig

    space = gym.spaces.Box(0.0, 1.0, (95,), np.float32)
    cnn = ScanCNN(space, features_dim=16, state_size=5)
    assert cnn.features_dim == 21
    obs = torch.rand(3, 95)
    out = cnn(obs)
    torch.testing.assert_close(out[:, 16:], obs[:, 90:])  # the state as it is
    changed = obs.clone()
    changed[:, 90:] += 1.0
    torch.testing.assert_close(cnn(changed)[:, :16], out[:, :16])  # the ranges' features ignore it
    kwargs = PPOConfig(encoder=Encoder.CNN, env_kwargs={"scan_state": True}).policy_kwargs()
    assert kwargs["features_extractor_kwargs"] == {"state_size": 5}
    assert PPOConfig(encoder=Encoder.CNN).policy_kwargs()["features_extractor_kwargs"] == {"state_size": 0}
    with pytest.raises(ValueError, match="at least 32 ranges before 5 state values"):
        ScanCNN(gym.spaces.Box(0.0, 1.0, (36,), np.float32), state_size=5)


def test_a_policy_is_evaluated_with_the_interface_it_was_trained_on(tmp_path) -> None:
    from agents.evaluate import evaluate, make_controller
    from agents.policy import load_policy
    from agents.ppo import PPOConfig, train

    options = {"steering": "angle", "reward": {"collision": 30.0}, "vehicle": {"max_speed": 1.0}}
    cfg = PPOConfig(n_steps=64, batch_size=64, n_epochs=1, env_kwargs=options)
    final = train(scenario="straight", total_timesteps=128, n_envs=2, out_dir=tmp_path, eval_freq=10**9,
                  progress_bar=False, config=cfg)  # fmt: skip
    interface = {"steering": "angle", "vehicle": {"max_speed": 1.0}}  # the reward is the evaluation's own
    assert load_policy(final).env_options == interface
    assert make_controller(f"ppo:{final}", None).env_options == interface
    results = evaluate([f"ppo:{final}"], ["straight"], 1, 0, progress=False)
    assert results["straight"]["ppo-edges"]["episodes"] == 1
    assert results["straight"]["ppo-edges"]["mean_speed"] <= 1.0 + 1e-6  # it drove the machine it learned on


def test_state_dependent_exploration_is_wired_and_validated() -> None:
    from agents.ppo import PPOConfig, make_model

    venv = make_native_vec_env("straight", "edges", 2, seed=0)
    model = make_model(venv, PPOConfig(n_steps=32, batch_size=32, n_epochs=1, use_sde=True, sde_sample_freq=8), seed=0)
    assert model.use_sde and model.sde_sample_freq == 8
    model.learn(64)
    venv.close()
    with pytest.raises(ValueError, match="sde_sample_freq must be -1 or an integer >= 1"):
        PPOConfig(sde_sample_freq=0)
