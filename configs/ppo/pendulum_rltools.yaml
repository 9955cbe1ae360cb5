# PPO on Pendulum-v1 at RLtools' standalone Pendulum PPO settings (issue #16's per-process
# comparison with the fastest C++ peer): 4 envs × 1024 steps per rollout, 307,200 steps (75
# updates), 2 epochs of minibatch 256, 2 × 64 ReLU actor and critic, lr 1e-3, γ 0.9, GAE λ 0.95,
# initial σ 2, and one final evaluation of 1000 episodes (RLtools' run ends with one).
defaults:
  - env: pendulum
  - agent: ppo
  - runner: on_policy
  - _self_
seed: 0
env:
  num_envs: 4
agent:
  gamma: 0.9
  returns: gae
  gae_lambda: 0.95
  normalize_advantages: true
  standardize_returns: false
  actor_activation: relu
  critic_activation: relu
  critic_uses_previous_action: false
  lr_actor: 1.0e-3
  lr_critic: 1.0e-3
  weight_decay: 0.0
  initial_log_std: 0.6931471805599453   # log 2
  updaters:
    - type: Proximal
      num_sgd_iters: 2
      batch_size: 256
      clip_eps: 0.2
runner:
  rollout_steps: 1024
  total_steps: 307200
  report_every: 40960
  eval_every: 1000000000   # no periodic evaluation: the final one only
  eval_episodes: 1000
