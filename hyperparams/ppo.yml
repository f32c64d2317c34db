# rl-zoo3 hyperparameters for MineNav: `train.py --policy scratch --observation scan`'s settings
# (mine_nav_tools.training's SCRATCH_*: plain PPO from a random start on the scan and the loader's
# state, on every family with the lidar's noise drawn per episode, commanding the articulation rate,
# the right turns mirrored, the open-side mirror on straight-on stretches):
#   python -m rl_zoo3.train --algo ppo --env MineNav-v5 --gym-packages mine_nav_env -conf hyperparams/ppo.yml
# Tuning with Optuna, several processes sharing one study:
#   python -m rl_zoo3.train --algo ppo --env MineNav-v5 --gym-packages mine_nav_env -conf hyperparams/ppo.yml \
#       -optimize --n-trials 20 --n-jobs 1 --study-name minenav --storage sqlite:///minenav.db
# Where it differs from train.py: rl-zoo3 steps the 16 envs in its own DummyVecEnv, and its evaluation
# env takes the same env_kwargs (train.py evaluates from the route's start, on the env's own reward).
MineNav-v5:
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_steps: 256
  batch_size: 512
  n_epochs: 5
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  use_sde: True
  sde_sample_freq: 16
  normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.995}"
  policy_kwargs: "dict(log_std_init=-2.0, net_arch=[64, 64])"
  env_wrapper:
    - agents.symmetry.CommandMirror:
        mirrored: right
        straight: open_side
  env_kwargs:
    scenario: [straight, turn, intersection, multi_intersection, irregular_intersection, stope, mixed, y_junction,
      slashed_crosscut, narrow_rough, s_bend, close_junctions]
    observation: scan
    scan_state: true
    steering: rate
    vehicle: {max_speed: 2.5}
    reward: {effort: 0.1}
    lidar_noise: {range_sigma: [0.005, 0.03], dropout_prob: [0.0, 0.05], dust_prob: [0.0, 0.01]}
    task: {start_along_route: 0.5}
