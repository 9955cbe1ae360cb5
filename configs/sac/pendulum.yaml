# SAC on Pendulum-v1 at rl-zoo's settings (hyperparams/sac.yml, Pendulum-v1: 20k steps,
# learning_rate 1e-3, the rest SB3's defaults: 2 × 256 ReLU, batch 256, buffer 1e6, tau 0.005,
# gamma 0.99, learning_starts 100, one gradient step per real step, automatic temperature).
# Differences: none in the algorithm; the evaluation schedule is ours (10 episodes every 1,000 steps).
defaults:
  - env: pendulum
  - runner: off_policy
  - _self_
seed: 0
env:
  num_envs: 1
agent:
  type: SAC
  lr: 1.0e-3
  gamma: 0.99
  tau: 0.005
  batch_size: 256
  buffer_size: 1000000
  learning_starts: 100
  gradient_steps: -1   # one per real transition
  actor_hidden: [256, 256]
  critic_hidden: [256, 256]
runner:
  total_steps: 20000
  train_freq: 1
  report_every: 1000
  eval_episodes: 10
