# SAC on Pendulum-v1 at RLtools' standalone settings (src/rl/environments/pendulum/sac/cpu/
# training.cpp): 2 × 64 ReLU actor and critics, batches of 100, a warm-up of 100 steps (one batch),
# a replay buffer as long as the run, one gradient step per real step, 10,000 steps, an
# evaluation every 1,000 steps. Adam at torch's defaults (lr 1e-3); tau, gamma and the temperature
# are SB3's defaults (0.005, 0.99, learned from 1.0 towards −1).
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
  batch_size: 100
  buffer_size: 10000
  learning_starts: 100
  gradient_steps: -1
  actor_hidden: [64, 64]
  critic_hidden: [64, 64]
runner:
  total_steps: 10000
  train_freq: 1
  report_every: 1000
  eval_episodes: 10
