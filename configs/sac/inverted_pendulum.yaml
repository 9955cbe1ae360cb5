# SAC on MuJoCo's InvertedPendulum-v4: Stable-Baselines3's defaults (rl-zoo lists no SAC settings
# for it): 2 × 256 ReLU, lr 3e-4, batch 256, buffer 1e6, tau 0.005, gamma 0.99, one gradient step
# per real step, automatic temperature; learning_starts 1,000 (SB3's 100 is below one episode of a
# balanced pole). The budget is Fig. 4.7's 100k. Not yet measured here.
defaults:
  - env: inverted_pendulum
  - runner: off_policy
  - _self_
seed: 0
env:
  num_envs: 1
agent:
  type: SAC
  lr: 3.0e-4
  learning_starts: 1000
runner:
  total_steps: 100000
  train_freq: 1
  report_every: 5000
  eval_episodes: 10
