# rl-zoo3 hyperparameters for MineNav (the same PPO settings as agents.ppo.PPOConfig; plain PPO
# from a random start, as `train.py --policy scratch`):
#   python -m rl_zoo3.train --algo ppo --env MineNav-v2 --gym-packages mine_nav_env -conf hyperparams/ppo.yml
# Tuning with Optuna, several processes sharing one study:
#   python -m rl_zoo3.train --algo ppo --env MineNav-v2 --gym-packages mine_nav_env -conf hyperparams/ppo.yml \
#       -optimize --n-trials 20 --n-jobs 1 --study-name minenav --storage sqlite:///minenav.db
MineNav-v2:
  n_envs: 4
  n_timesteps: !!float 3e6
  policy: 'MlpPolicy'
  n_steps: 512
  batch_size: 256
  n_epochs: 5
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: !!float 1e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.995}"
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=[64, 64])"
  env_kwargs:
    scenario: mixed
    observation: edges
