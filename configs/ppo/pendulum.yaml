# PPO on Pendulum-v1 (continuous torque).
defaults:
  - env: pendulum
  - agent: ppo
  - runner: on_policy
  - _self_
seed: 0
env:
  num_envs: 16
agent:
  gamma: 0.9          # measured: 0.95 left evaluations between -230 and -400 at 150k steps
  returns: gae
  gae_lambda: 0.95
  normalize_advantages: true
  standardize_returns: false  # measured: 10 of 10 seeds reached -200 (standardised: 9 of 10, finals to -716)
  lr_actor: 1.0e-3
  lr_critic: 1.0e-3
  weight_decay: 0.0
  initial_log_std: -0.5
  updaters:
    - type: Proximal
      num_sgd_iters: 10
      batch_size: 128
      clip_eps: 0.2
      entropy_coef: 0.0   # thesis §4.1.2: the entropy bonus for exploration (off here: not measured to help)
      kl_coef: 0.0        # thesis §4.1.2: the KL(π_old‖π_θ) penalty that stabilises the update (off here)
runner:
  rollout_steps: 128
  total_steps: 150000
  report_every: 8192
  eval_episodes: 10
