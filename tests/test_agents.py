import dataclasses
import json
import shutil
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
import yaml
from stable_baselines3.common.vec_env import VecNormalize

from agents import EDGES_ONLY, PIDFollower, PIDGains
from agents.envs import TrainingWrappers, make_vec_env
from agents.evaluate import METRICS, make_controller, run_episode
from agents.evaluate import main as evaluate_main
from agents.imitation import CriticWarmup, DaggerConfig, ImitationRegulariser, pretrain
from agents.policy import MedianDriver, PolicyFileError, load_policy
from agents.ppo import PPOConfig, make_model, train
from agents.residual import RESIDUAL_BRANCH_LAYOUT, RESIDUAL_LAYOUT, PIDResidual, ResidualAgent, ResidualConfig
from mine_nav_env import EDGE_LAYOUT as E
from mine_nav_env import ENV_ID  # importing mine_nav_env registers the env


@pytest.mark.parametrize(("family", "bound", "min_successes"), [("straight", 0.6, 5), ("turn", 0.8, 4)])
def test_pid_completes_straight_and_turn_with_bounded_lateral_error(
    family: str, bound: float, min_successes: int
) -> None:
    env = gym.make(ENV_ID, scenario=family)
    runs = [run_episode(env, make_controller("pid", env), seed) for seed in range(5)]
    done = [e for e in runs if e["success"]]
    assert len(done) >= min_successes, f"at least {min_successes} of 5 episodes reach the goal"
    assert max(e["lateral_max"] for e in done) < bound


def test_pid_gains_validate() -> None:
    with pytest.raises(ValueError, match="kp"):
        PIDGains().replace(kp=-1.0)
    with pytest.raises(ValueError, match="valid options"):
        PIDFollower(mode="zigzag")


def test_pid_holds_the_other_wall_when_one_edge_is_missing() -> None:
    pid = PIDFollower()
    obs = np.zeros(E.size, dtype=np.float32)
    obs[E.command.start + 1] = 1.0  # command straight
    obs[E.left_valid], obs[E.left_distance] = 1.0, 2.5 / 20  # left only, 2.5 m away = the default half width
    a = pid.act(obs)
    assert abs(a[0]) < 1e-6
    obs[E.left_distance] = 3.5 / 20  # left wall 1 m farther: the centre is to the left, steer left
    pid.reset()
    assert pid.act(obs)[0] > 0
    assert pid.act(obs)[1] < 2 * pid.gains.speed.cruise / 4.0 - 1.0, "slows down with an edge missing"


@pytest.fixture(scope="module")
def trained(tmp_path_factory, drift_fields) -> Path:
    out = tmp_path_factory.mktemp("ppo")
    (out / "drift.yaml").write_text(yaml.safe_dump(drift_fields()))
    cfg = PPOConfig(n_steps=256, batch_size=64, n_epochs=4, learning_rate=1e-3)
    train(
        observation="edges",
        scenario=str(out / "drift.yaml"),
        total_timesteps=3072,
        n_envs=2,
        seed=0,
        out_dir=out / "run",
        eval_freq=1024,
        eval_episodes=2,
        checkpoint_freq=1024,
        config=cfg,
        progress_bar=False,
        vec_env="in_process",
    )
    return out


@pytest.mark.slow
def test_short_ppo_run_improves_its_return(trained: Path) -> None:
    """Every evaluation replays the same episodes, so the curve moves only with the policy: after
    3,072 steps it reaches the goal every time, with a return well above the first evaluation's."""
    curve = json.loads((trained / "run" / "eval_curve.json").read_text())
    assert [p["steps"] for p in curve] == [1024, 2048, 3072]
    assert curve[-1]["success_rate"] == 1.0
    assert curve[-1]["mean_return"] > curve[0]["mean_return"] + 15.0


@pytest.mark.slow
def test_saved_policy_loads_and_acts(trained: Path) -> None:
    policy = load_policy(trained / "run" / "final")
    assert policy.observation == "edges" and policy.vecnormalize is not None
    env = gym.make(ENV_ID, scenario=str(trained / "drift.yaml"))
    obs, _ = env.reset(seed=0)
    rms, vn = policy.vecnormalize.obs_rms, policy.vecnormalize
    expected = np.clip((obs - rms.mean) / np.sqrt(rms.var + vn.epsilon), -vn.clip_obs, vn.clip_obs)
    np.testing.assert_array_equal(policy.normalize(obs), expected.astype(np.float32))
    act = policy.act(obs)
    assert act.shape == (2,) and np.all(np.abs(act) <= 1.0 + 1e-6)


@pytest.mark.slow
def test_resume_continues_the_step_count(trained: Path) -> None:
    """From a checkpoint (its statistics beside it, as SB3 names them) to the total asked for."""
    ckpt = sorted((trained / "run" / "checkpoints").glob("ppo_*_steps.zip"))[-1]
    steps_before = int(ckpt.stem.split("_")[1])
    final = train(
        observation="edges",
        scenario=str(trained / "drift.yaml"),
        total_timesteps=steps_before + 1024,
        n_envs=2,
        seed=1,
        out_dir=trained / "resumed",
        resume=ckpt,
        eval_freq=10_000,
        config=PPOConfig(n_steps=256, batch_size=64),
        progress_bar=False,
        vec_env="in_process",
    )
    meta = json.loads((final / "meta.json").read_text())
    assert meta["steps"] >= steps_before + 1024 and meta["trained_from"] == "scratch"


def test_start_along_route_reaches_the_training_envs_task_only() -> None:
    from mine_nav_env.config import TaskConfig

    plain = PPOConfig(env_kwargs={"task": {"stall_time": 10.0}, "steering": "angle"})
    assert plain.training_env_kwargs() == plain.env_kwargs
    given = dataclasses.replace(plain, start_along_route=0.5).training_env_kwargs()
    assert given == {"task": {"stall_time": 10.0, "start_along_route": 0.5}, "steering": "angle"}
    typed = PPOConfig(env_kwargs={"task": TaskConfig(stall_time=10.0)}, start_along_route=0.5).training_env_kwargs()
    assert typed["task"]["stall_time"] == 10.0 and typed["task"]["start_along_route"] == 0.5
    with pytest.raises(ValueError, match=r"PPOConfig\.start_along_route must lie in \[0\.0, 1\.0\]"):
        PPOConfig(start_along_route=-0.1)
    extra = dataclasses.replace(
        plain,
        start_along_route=0.5,
        training_only_env_kwargs={"roadway": {"side_branch_straight": 0.8}, "task": {"stall_time": 5.0}},
    )
    assert extra.training_env_kwargs() == {
        "task": {"stall_time": 5.0, "start_along_route": 0.5},
        "steering": "angle",
        "roadway": {"side_branch_straight": 0.8},
    }
    assert extra.env_kwargs == plain.env_kwargs  # evaluation's options stay as they are


def test_bad_model_path_gives_clear_error(tmp_path: Path) -> None:
    with pytest.raises(PolicyFileError, match="no policy here"):
        load_policy(tmp_path / "nothing")
    (tmp_path / "model.zip").write_bytes(b"not a zip")
    with pytest.raises(PolicyFileError, match="not a readable"):
        load_policy(tmp_path)
    with zipfile.ZipFile(tmp_path / "model.zip", "w") as z:
        z.writestr("data", "{}")
    with pytest.raises(PolicyFileError, match=r"model\.zip"):
        load_policy(tmp_path / "model.zip")


def test_evaluate_on_a_scenario_file_writes_the_json(tmp_path: Path, drift_file) -> None:
    f = drift_file()
    out = tmp_path / "eval.json"
    evaluate_main(
        [
            "--controller",
            "pid",
            "--controller",
            "oracle",
            "--scenario-file",
            str(f),
            "--episodes",
            "2",
            "--seed",
            "4",
            "--json",
            str(out),
            "--plots",
            str(tmp_path),
        ]
    )
    data = json.loads(out.read_text())
    row = data["results"]["drift"]["pid"]
    for key in METRICS:
        assert key in row
    assert row["success_rate"] == 1.0 and row["collision_rate"] == 0.0
    assert 0 < row["mean_speed"] <= 4.0 and row["min_clearance"] > 0
    assert (tmp_path / "trajectories_drift.png").is_file()


@pytest.mark.parametrize("steering", ["rate", "angle"])
def test_articulation_rate_is_the_rate_commanded_whatever_the_steering(steering: str) -> None:
    from agents.evaluate import Controller, run_episode

    still = {"start_lateral_noise": 0.0, "start_heading_noise_deg": 0.0}
    env = gym.make(ENV_ID, scenario="straight", steering=steering, task=still)
    ctrl = Controller("quarter lock", "edges", lambda: None, lambda obs, info: np.array([0.25, -1.0], np.float32))
    episode = run_episode(env, ctrl, 0)  # standing, until the stall truncation after 15 s
    assert episode["articulation_effort"] == pytest.approx(0.25)
    if steering == "rate":  # the action is the rate
        assert episode["articulation_rate"] == pytest.approx(0.25)
    else:  # a target of 10.5 deg: about 7 steps at the 1.5 deg-per-step limit, then none, over 150 steps
        assert 7 / 151 <= episode["articulation_rate"] < 0.08


def test_evaluate_tells_controllers_of_one_name_apart_by_their_specs(tmp_path: Path, drift_file) -> None:
    shipped = Path(__file__).parents[1] / "models" / "scan"
    for run in ("a", "b"):
        shutil.copytree(shipped, tmp_path / run / "final")
    f = drift_file()
    out = tmp_path / "eval.json"
    specs = [f"ppo:{tmp_path / run / 'final'}" for run in ("a", "b")]
    argv = ["--controller", "pid", "--scenario-file", str(f), "--episodes", "1", "--json", str(out)]
    version = json.loads((shipped / "meta.json").read_text())["env_id"].split("-v")[1]
    evaluate_main([*argv, "--controller", specs[0], "--controller", specs[1], "--env-version", version])
    names = list(json.loads(out.read_text())["results"]["drift"])
    assert names == ["pid", f"ppo-scan ({specs[0]})", f"ppo-scan ({specs[1]})"]


class _Fixed:
    """A stand-in policy whose driver always gives one action."""

    def __init__(self, action: list[float]) -> None:
        self.action = np.array(action, np.float32)

    def driver(self):
        return self

    def reset(self) -> None:
        pass

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.action


def test_the_median_driver_takes_each_action_component_from_the_majority() -> None:
    driver = MedianDriver([_Fixed([0.1, 1.0]), _Fixed([0.5, -1.0]), _Fixed([0.3, 0.2])])
    np.testing.assert_array_equal(driver.act(np.zeros(3)), np.array([0.3, 0.2], np.float32))


@pytest.mark.slow
def test_evaluate_drives_several_policies_by_the_median_of_their_actions(tmp_path: Path, drift_file, capsys) -> None:
    shipped = Path(__file__).parents[1] / "models" / "scan"
    for run in ("a", "b", "c"):
        shutil.copytree(shipped, tmp_path / run / "final")
    version = json.loads((shipped / "meta.json").read_text())["env_id"].split("-v")[1]
    argv = ["--scenario-file", str(drift_file()), "--episodes", "1", "--env-version", version]
    alone = evaluate_main([*argv, "--controller", f"ppo:{tmp_path / 'a' / 'final'}"])["drift"]["ppo-scan"]
    three = ",".join(str(tmp_path / run / "final") for run in ("a", "b", "c"))
    together = evaluate_main([*argv, "--controller", f"ppo:{three}"])["drift"]["ppo-scan-median-of-3"]
    assert together == alone  # the median of three equal actions is that action, step after step
    meta = tmp_path / "c" / "final" / "meta.json"
    meta.write_text(json.dumps({**json.loads(meta.read_text()), "observation": "edges"}))
    with pytest.raises(SystemExit, match="2"):
        evaluate_main([*argv, "--controller", f"ppo:{three}"])
    assert "must share their interface" in capsys.readouterr().err


def test_evaluate_drives_the_env_version_it_is_given(v2_policy: Path, drift_file, capsys) -> None:
    t_junction = ["--scenario-file", str(Path(__file__).parents[1] / "scenarios" / "t_junction_right.yaml")]
    pid = ["--controller", "pid", *t_junction, "--episodes", "1"]
    # v3's openings take the T's wall across the heading as the branch wall; v2's do not (README)
    assert evaluate_main(pid)["t_junction_right"]["pid"]["success_rate"] == 1.0
    assert evaluate_main([*pid, "--env-version", "2"])["t_junction_right"]["pid"]["success_rate"] == 0.0
    policy = ["--controller", f"ppo:{v2_policy}", "--scenario-file", str(drift_file()), "--episodes", "1"]
    with pytest.raises(SystemExit, match="2"):
        evaluate_main(policy)
    assert f"trained on MineNav-v2, not {ENV_ID} (--env-version" in capsys.readouterr().err
    assert evaluate_main([*policy, "--env-version", "2"])["drift"]["ppo:old"]["success_rate"] == 1.0


def test_evaluate_rejects_unknown_family(capsys) -> None:
    with pytest.raises(SystemExit, match="2"):
        evaluate_main(["--controller", "pid", "--scenarios", "moon"])
    assert "unknown scenario family 'moon'" in capsys.readouterr().err


def test_evaluate_takes_the_pid_gains_and_rejects_bad_ones(capsys) -> None:
    with pytest.raises(SystemExit, match="2"):
        evaluate_main(["--controller", "pid", "--scenarios", "straight", "--pid-plan-square-cone-deg", "120"])
    assert "square_cone_deg must lie in [0.0, 90.0]" in capsys.readouterr().err
    with pytest.raises(SystemExit, match="2"):
        evaluate_main(["--controller", "pid", "--scenarios", "straight", "--pid-loop-kp", "fast"])
    assert "--pid-loop-kp" in capsys.readouterr().err
    slow = ["--controller", "pid", "--scenarios", "straight", "--episodes", "1", "--pid-speed-cruise", "1.5"]
    assert evaluate_main(slow)["straight"]["pid"]["mean_speed"] < 1.55  # the default cruises at 2.5 m/s


def test_linear_learning_rate_schedule_falls_to_zero() -> None:
    venv = VecNormalize(make_vec_env("straight", "edges", 1, 0, subprocess=False))
    constant = make_model(venv, PPOConfig(learning_rate=3e-4), seed=0)
    linear = make_model(venv, PPOConfig(learning_rate=3e-4, lr_schedule="linear"), seed=0)
    assert [constant.lr_schedule(p) for p in (1.0, 0.5, 0.0)] == [3e-4] * 3
    assert [linear.lr_schedule(p) for p in (1.0, 0.5, 0.0)] == pytest.approx([3e-4, 1.5e-4, 0.0])
    with pytest.raises(ValueError, match=r"PPOConfig\.lr_schedule.*'constant'.*'linear'"):
        PPOConfig(lr_schedule="cosine")


def test_dagger_config_validates() -> None:
    with pytest.raises(ValueError, match="beta_decay"):
        DaggerConfig(beta_decay=1.5)
    with pytest.raises(ValueError, match="iterations"):
        DaggerConfig(iterations=0)
    with pytest.raises(ValueError, match="oracle_look_ahead"):
        DaggerConfig(oracle_look_ahead=0.0)


@pytest.mark.slow
def test_residual_dagger_fits_the_oracles_steering_corrections() -> None:
    residual = ResidualConfig()
    venv = VecNormalize(
        make_vec_env("turn", "edges", 1, 0, subprocess=False, wrappers=TrainingWrappers(residual=residual))
    )
    model = make_model(venv, PPOConfig(), seed=0)
    config = DaggerConfig(iterations=2, steps_per_iteration=2000, epochs=20)
    history, (x, y) = pretrain(model, venv, "turn", "edges", config, 0, False, residual)
    assert x.shape == (4000, RESIDUAL_BRANCH_LAYOUT.size) and np.all(y[:, 1] == 0.0) and np.abs(y[:, 0]).max() > 0.1
    assert history[-1]["loss"] < 0.2 * np.mean(y**2), "the fit explains most of the corrections"
    assert model.policy.log_std.detach().mean().item() == pytest.approx(residual.log_std)


@pytest.mark.slow
def test_dagger_actor_imitates_the_pid_on_a_straight_drift(drift_file) -> None:
    scenario = str(drift_file())
    venv = VecNormalize(make_vec_env(scenario, "edges", 1, 0, subprocess=False))
    model = make_model(venv, PPOConfig(), seed=0)
    history, _ = pretrain(
        model, venv, scenario, "edges", DaggerConfig(iterations=2, steps_per_iteration=1500, epochs=20), 0, False
    )
    assert [h["beta"] for h in history] == [1.0, DaggerConfig().beta_decay]
    assert history[-1]["loss"] < 0.01, "the actor fits the PID's actions"
    assert model.policy.log_std.detach().mean().item() == pytest.approx(DaggerConfig().log_std)
    env = gym.make(ENV_ID, scenario=scenario, observation="both")
    pid = PIDFollower.for_env(env, EDGES_ONLY)  # the teacher's: on the edges alone
    obs, _ = env.reset(seed=5)
    pid.reset()
    gaps = []
    for _ in range(60):  # the cloned actor and the PID agree along the cloned actor's own drive
        x = np.clip((obs["edges"] - venv.obs_rms.mean) / np.sqrt(venv.obs_rms.var + venv.epsilon), -10, 10)
        action, _ = model.predict(x.astype(np.float32), deterministic=True)
        gaps.append(np.abs(action - pid.act(obs["edges"])).max())
        obs, _, term, trunc, info = env.step(action)
        if term or trunc:
            break
    assert not info["collision"]
    assert np.median(gaps) < 0.1


def test_critic_warmup_freezes_then_frees_the_actor() -> None:
    venv = VecNormalize(make_vec_env("straight", "edges", 1, 0, subprocess=False))
    policy = make_model(venv, PPOConfig(), seed=0).policy
    warm = CriticWarmup(policy, 100)
    assert not policy.action_net.weight.requires_grad and policy.value_net.weight.requires_grad
    warm.update(99)
    assert not policy.log_std.requires_grad
    warm.update(100)
    assert policy.action_net.weight.requires_grad and policy.log_std.requires_grad


def test_imitation_regulariser_pulls_the_actor_to_the_labels_after_the_warm_up() -> None:
    venv = VecNormalize(make_vec_env("straight", "edges", 1, 0, subprocess=False))
    model = make_model(venv, PPOConfig(learning_rate=1e-3), seed=0)
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, (512, *venv.observation_space.shape)).astype(np.float32)
    y = np.tile(np.array([0.3, -0.2], dtype=np.float32), (512, 1))
    reg = ImitationRegulariser(model, venv, (x, y), DaggerConfig(critic_warmup_steps=10, bc_steps_per_update=20))
    before = model.policy.action_net.weight.detach().clone()
    reg.after_update()
    assert torch.equal(before, model.policy.action_net.weight), "nothing during the critic warm-up"
    reg.on_step(10)
    for _ in range(10):
        reg.after_update()
    action, _ = model.predict(x[:50], deterministic=True)
    assert np.abs(action - y[:50]).max() < 0.1


def test_zero_residual_drives_exactly_like_the_pid() -> None:
    plain = gym.make(ENV_ID, scenario="intersection")
    wrapped = PIDResidual(gym.make(ENV_ID, scenario="intersection"))
    pid = PIDFollower.for_env(plain)
    obs, _ = plain.reset(seed=3)
    pid.reset()
    wobs, _ = wrapped.reset(seed=3)
    zero = np.zeros(2, dtype=np.float32)
    for _ in range(200):
        action = pid.act(obs)
        n = E.size  # the branch (v2) follows the PID's memory
        np.testing.assert_array_equal(wobs, np.concatenate([obs[:n], action, pid.memory(), obs[n:]]))
        obs, r, term, trunc, info = plain.step(action)
        wobs, wr, wterm, wtrunc, winfo = wrapped.step(zero)
        assert (r, term, trunc) == (wr, wterm, wtrunc) and info["pose"] == winfo["pose"]
        if term or trunc:
            break


def test_residual_moves_the_pid_action_by_scale_and_clips() -> None:
    agent = ResidualAgent(PIDFollower(), ResidualConfig(scale=0.5))
    obs = np.zeros(E.size, dtype=np.float32)
    obs[[E.left_valid, E.right_valid, E.command.start + 1]] = 1.0
    obs[[E.left_distance, E.right_distance]] = 2.5 / 20  # centred between both walls: the PID steers straight
    pid_action = agent.observe(obs)[RESIDUAL_LAYOUT.pid_action]
    np.testing.assert_allclose(agent.action(np.array([0.4, -0.2])), np.clip(pid_action + np.array([0.2, -0.1]), -1, 1))
    assert np.all(agent.action(np.array([1.0, 1.0]) * 10) <= 1.0)


def test_residual_wrapper_rejects_bad_input() -> None:
    with pytest.raises(ValueError, match="observation='edges'"):
        PIDResidual(gym.make(ENV_ID, observation="scan"))
    with pytest.raises(ValueError, match="scale"):
        ResidualConfig(scale=0.0)
    with pytest.raises(ValueError, match="log_std"):
        ResidualConfig(log_std=3.0)
    env = PIDResidual(gym.make(ENV_ID, scenario="straight"))
    env.reset(seed=0)
    pose = env.unwrapped._world.pose
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0]))
    assert env.unwrapped._world.pose == pose


@pytest.mark.slow
def test_residual_policy_starts_exactly_at_the_pid(tmp_path: Path, drift_file) -> None:
    """Within the critic warm-up the residual stays zero: the saved policy drives as the PID does,
    and every evaluation, replaying the same episodes, scores the same."""
    drift = drift_file()
    final = train(
        observation="edges",
        scenario=str(drift),
        total_timesteps=512,
        n_envs=2,
        seed=0,
        out_dir=tmp_path / "run",
        eval_freq=256,
        eval_episodes=2,
        config=PPOConfig(n_steps=128, batch_size=64),
        progress_bar=False,
        vec_env="in_process",
        residual=ResidualConfig(critic_warmup_steps=10_000),
    )
    curve = json.loads((tmp_path / "run" / "eval_curve.json").read_text())
    assert len(curve) == 3 and len({c["mean_return"] for c in curve}) == 1
    driver = load_policy(final).driver()
    env = gym.make(ENV_ID, scenario=str(drift))
    pid = PIDFollower.for_env(env)
    obs, _ = env.reset(seed=1)
    driver.reset()
    pid.reset()
    for _ in range(50):
        action = driver.act(obs)
        np.testing.assert_array_equal(action, pid.act(obs))
        obs, *_ = env.step(action)
    # the residual is bound to the PID it was trained on: its gains travel in meta.json
    meta_file = final / "meta.json"
    meta = json.loads(meta_file.read_text())
    assert meta["pid_gains"] == dataclasses.asdict(EDGES_ONLY)  # on the edges alone: the plan
    assert meta["trained_from"] == "residual"
    meta["pid_gains"]["loop"]["kp"] = 0.9
    meta_file.write_text(json.dumps(meta))
    assert load_policy(final).driver().agent.pid.gains == EDGES_ONLY.replace(kp=0.9)


def test_pid_memory_flags_the_junction_plan() -> None:
    """Before the junction the memory is the half-width alone; once the commanded side opens
    the plan flag is up and the axle sits behind the planned corner (negative x in its frame)."""
    env = gym.make(ENV_ID, scenario="intersection")
    pid = PIDFollower.for_env(env)
    obs, _ = env.reset(seed=3)
    pid.reset()
    half_width = env.unwrapped.config.roadway.design_width / 2
    np.testing.assert_array_equal(pid.memory(), np.float32([0, 0, 0, 0, half_width / 5]))
    planned = []
    for _ in range(400):
        obs, _, term, trunc, _ = env.step(pid.act(obs))
        if pid.plan is not None:
            planned.append(pid.memory())
        if term or trunc:
            break
    assert planned, "the PID laid no plan through the junction"
    first = planned[0]
    assert first[0] == 1.0 and first[1] < 0.0 and abs(first[3]) < 0.3


def test_oracle_teacher_drives_the_oracle_and_labels_only_roadway_following() -> None:
    """The teacher's expert residual, through the PID, is the oracle's action: driving it retraces
    the oracle's own path. Its labels are zero in junction manoeuvres and on the speed channel."""
    from agents import OracleFollower
    from agents.envs import OracleLabels
    from agents.imitation import _OracleResidualTeacher

    cfg = ResidualConfig(scale=0.5)
    plain = gym.make(ENV_ID, scenario="intersection")
    oracle = OracleFollower.for_env(plain)
    obs, info = plain.reset(seed=3)
    oracle.reset()
    wrapped = PIDResidual(OracleLabels(gym.make(ENV_ID, scenario="intersection")), cfg)
    wobs, winfo = wrapped.reset(seed=3)
    teacher = _OracleResidualTeacher(cfg.scale)
    labels, planning = [], []
    for _ in range(600):
        teacher.oracle = winfo["oracle_action"][None]
        _, label, exact = teacher.label(wobs[None])
        labels.append(label[0])
        planning.append(wobs[RESIDUAL_LAYOUT.plan] > 0.5 or wobs[RESIDUAL_LAYOUT.command.start + 1] < 0.5)
        obs, _, term, trunc, info = plain.step(oracle.act_info(obs, info))
        wobs, _, wterm, wtrunc, winfo = wrapped.step(exact[0])
        np.testing.assert_allclose(winfo["pose"], info["pose"], atol=1e-4)
        assert (wterm, wtrunc) == (term, trunc)
        if term or trunc:
            break
    assert info["success"] and winfo["success"]
    labels, planning = np.array(labels), np.array(planning)
    assert planning.any() and (~planning).any()
    assert np.all(labels[planning] == 0.0) and np.all(labels[:, 1] == 0.0)
    assert np.abs(labels[~planning, 0]).max() > 0.0 and np.abs(labels).max() <= 1.0


@pytest.mark.parametrize("name", ["edges", "scan"])
def test_shipped_models_drive_a_straight_drift_to_the_goal(name: str) -> None:
    path = Path(__file__).parents[1] / "models" / name
    env_id = json.loads((path / "meta.json").read_text())["env_id"]
    policy = load_policy(path, env_id)
    env = gym.make(env_id, scenario="straight", observation=policy.observation, **policy.env_options)
    driver = policy.driver()
    obs, _ = env.reset(seed=0)
    driver.reset()
    while True:
        obs, _, term, trunc, info = env.step(driver.act(obs))
        if term or trunc:
            break
    assert info["success"]


def test_the_main_job_trains_from_scratch_on_every_family_with_lidar_noise() -> None:
    import importlib.util

    from mine_nav_env import FAMILIES

    spec = importlib.util.spec_from_file_location("train_cli", Path(__file__).parents[1] / "train.py")
    cli = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cli)
    args = cli.parse([])
    assert (args.policy, args.observation, args.timesteps) == ("scratch", "scan", 1_000_000)
    assert args.scenarios.split(",") == list(FAMILIES)
    assert args.ppo.training_only_env_kwargs["lidar_noise"]["range_sigma"] == [0.005, 0.03]
    assert args.report_tiers == ["families", "validation"] and args.report_episodes == 10
    assert cli.parse(["--policy", "dagger"]).timesteps == 300_000
    with pytest.raises(SystemExit, match="2"):
        cli.parse(["--observation", "scan", "--policy", "residual"])


def test_a_scratch_scan_run_sees_the_scan_state_and_its_mirror(tmp_path: Path) -> None:
    from mine_nav_tools.training import SCRATCH_ENV, parse, train_kwargs

    args = parse(["--policy", "scratch"])
    edges = train_kwargs(args, "edges", 0, tmp_path, "scratch")["config"]
    scan = train_kwargs(args, "scan", 0, tmp_path, "scratch")["config"]
    assert edges.mirror_turn.value == "right" and "scan_state" not in edges.env_kwargs
    assert scan.mirror_turn.value == "right" and scan.env_kwargs == {**SCRATCH_ENV, "scan_state": True}
    assert edges.lr_schedule.value == scan.lr_schedule.value == "linear"
    # the open-side mirror compares the scan's halves: edges runs keep the latch, and say so when asked for it
    assert scan.mirror_straight.value == "open_side" and edges.mirror_straight.value == "latch"
    assert parse(["--policy", "scratch", "--ppo-mirror-turn", "none"]).ppo.mirror_straight.value == "latch"
    with pytest.raises(SystemExit):
        parse(["--policy", "scratch", "--observation", "edges", "--ppo-mirror-straight", "open_side"])
    with pytest.raises(SystemExit):  # the start-up coin is the latch's
        parse(["--policy", "scratch", "--observation", "scan", "--ppo-mirror-start-up", "0.5"])
    assert parse(["--policy", "scratch", "--ppo-lr-schedule", "constant"]).ppo.lr_schedule.value == "constant"
    # the command line's env options update SCRATCH_ENV's concern by concern, field by field
    given = parse(["--policy", "scratch", "--ppo-env-kwargs", '{"reward": {"stall": 20.0}}']).ppo
    assert given.env_kwargs["reward"] == {"effort": 0.1, "stall": 20.0}
    assert given.env_kwargs["vehicle"] == SCRATCH_ENV["vehicle"]
    residual = parse(["--policy", "residual", "--observation", "edges"])
    assert residual.ppo.lr_schedule.value == "constant"  # the residual's fine-tuning
    given = parse(["--policy", "scratch", "--ppo-env-kwargs", '{"scan_state": false}'])
    assert train_kwargs(given, "scan", 0, tmp_path, "scratch")["config"].env_kwargs["scan_state"] is False
    dagger = train_kwargs(parse(["--policy", "dagger"]), "scan", 0, tmp_path, "dagger")["config"]
    assert "scan_state" not in dagger.env_kwargs and dagger.mirror_turn.value == "none"
    # the evaluation: every 250k steps, or four times in a shorter run; 20 episodes; the others' defaults
    assert (args.eval_freq, args.eval_episodes) == (250_000, 20)
    short = parse(["--policy", "scratch", "--timesteps", "300000"])
    assert (short.eval_freq, short.eval_episodes) == (75_000, 20)
    assert (residual.eval_freq, residual.eval_episodes) == (50_000, 10)


def test_train_cli_exposes_every_config_field_with_its_doc(capsys) -> None:
    import importlib.util

    from mine_nav_common.options import field_docs

    spec = importlib.util.spec_from_file_location("train_cli", Path(__file__).parents[1] / "train.py")
    cli = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cli)
    args = cli.parse(
        [
            "--policy",
            "dagger",
            *("--ppo-learning-rate", "3e-4", "--ppo-net-arch", "32", "32", "--no-ppo-normalize-reward"),
            *(
                "--ppo-env-kwargs",
                '{"reward": {"collision": 50}}',
                "--dagger-iterations",
                "2",
                "--residual-scale",
                "0.3",
            ),
        ]
    )
    assert args.ppo == PPOConfig(
        learning_rate=3e-4, net_arch=(32, 32), normalize_reward=False, env_kwargs={"reward": {"collision": 50}}
    )
    assert args.dagger == dataclasses.replace(DaggerConfig(), iterations=2)
    assert args.residual == ResidualConfig(scale=0.3)
    assert cli.parse(["--policy", "dagger"]).ppo == PPOConfig(), "nothing given: the defaults"
    with pytest.raises(SystemExit, match="2"):
        cli.parse(["--ppo-gamma", "1.5"])
    assert "PPOConfig.gamma must lie in [0.0, 1.0]" in capsys.readouterr().err
    with pytest.raises(SystemExit, match="0"):
        cli.parse(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    for cls, prefix in ((PPOConfig, "ppo"), (DaggerConfig, "dagger"), (ResidualConfig, "residual")):
        for field in dataclasses.fields(cls):
            assert f"--{prefix}-{field.name.replace('_', '-')}" in text
            assert " ".join(field_docs(cls)[field.name].replace("``", "").split()[:4]) in text, (
                f"{cls.__name__}.{field.name}"
            )


def test_a_policy_refuses_another_env_id(tmp_path: Path) -> None:
    shipped = Path(__file__).parents[1] / "models" / "edges"
    trained_on = json.loads((shipped / "meta.json").read_text())["env_id"]
    assert load_policy(shipped, trained_on).meta["env_id"] == trained_on
    with pytest.raises(PolicyFileError, match=f"trained on {trained_on}, not MineNav-v1"):
        load_policy(shipped, env_id="MineNav-v1")
