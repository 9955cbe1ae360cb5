# PPO on MuJoCo's InvertedPendulum-v4, after CleanRL's ppo_continuous_action (γ 0.99, GAE λ 0.95,
# 10 epochs, clip 0.2, lr 3e-4, orthogonal initialisation, raw-return critic), with 8 environments.
defaults:
  - env: inverted_pendulum
  - agent: ppo
  - runner: on_policy
  - _self_
seed: 0
agent:
  gamma: 0.99
  returns: gae
  gae_lambda: 0.95
  normalize_advantages: true
  standardize_returns: false
  critic_uses_previous_action: false
  actor_activation: tanh
  critic_activation: tanh
  orthogonal_init: true
  lr_actor: 3.0e-4
  lr_critic: 3.0e-4
  weight_decay: 0.0
  initial_log_std: 0.0
  updaters:
    - type: Proximal
      num_sgd_iters: 10
      num_minibatches: 32
      clip_eps: 0.2
      max_grad_norm: 0.5
      entropy_coef: 0.0   # thesis §4.1.2: the entropy bonus for exploration (off here, as CleanRL's)
      kl_coef: 0.0        # thesis §4.1.2: the KL(π_old‖π_θ) penalty that stabilises the update (off here)
runner:
  rollout_steps: 128
  total_steps: 100000
  report_every: 4096
  eval_episodes: 10
