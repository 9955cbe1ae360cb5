# SAC on MuJoCo's Hopper-v4 at rl-zoo's settings (hyperparams/sac.yml, Hopper-v3: 1M steps,
# learning_starts 10,000, the rest SB3's defaults: 2 × 256 ReLU, lr 3e-4, batch 256, buffer 1e6,
# tau 0.005, gamma 0.99, one gradient step per real step, automatic temperature). Not yet
# measured here (1M gradient steps at 2 × 256: about two CPU-hours at bench/sac_sps's rate).
defaults:
  - env: hopper
  - runner: off_policy
  - _self_
seed: 0
env:
  num_envs: 1
agent:
  type: SAC
  lr: 3.0e-4
  learning_starts: 10000
runner:
  total_steps: 1000000
  train_freq: 1
  report_every: 10000
  eval_episodes: 10
