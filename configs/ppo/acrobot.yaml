# PPO on Acrobot-v1.
defaults:
  - env: acrobot
  - agent: ppo
  - runner: on_policy
  - _self_
seed: 0
agent:
  gamma: 0.99
  returns: gae
  gae_lambda: 0.94
  normalize_advantages: true
  lr_actor: 1.0e-3
  lr_critic: 1.0e-3
  weight_decay: 0.0
  updaters:
    - type: Proximal
      num_sgd_iters: 4
      batch_size: 256
      clip_eps: 0.2
      entropy_coef: 0.0   # thesis §4.1.2: the entropy bonus for exploration (off here: not measured to help)
      kl_coef: 0.0        # thesis §4.1.2: the KL(π_old‖π_θ) penalty that stabilises the update (off here)
runner:
  rollout_steps: 64
  total_steps: 200000
  report_every: 8192
  eval_episodes: 10
