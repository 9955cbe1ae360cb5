# PPO on MuJoCo's Hopper-v4, after CleanRL's ppo_continuous_action (γ 0.99, GAE λ 0.95, 2048 steps
# per update, 10 epochs of 32 minibatches, clip 0.2, lr 3e-4 annealed to 0, orthogonal
# initialisation, raw-return critic), with 8 environments and without observation normalisation.
defaults:
  - env: hopper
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
  # CleanRL anneals the learning rate linearly to 0 over the run (keyed on the real steps, so any
  # runner.total_steps anneals to its end). Measured without annealing (seed 0): deterministic
  # evaluations reached 3,500 at 500k steps and fell back to 1,650 by 1M.
  lr_schedule: linear
  lr_min_fraction: 0.0
  updaters:
    - type: Proximal
      num_sgd_iters: 10
      num_minibatches: 32
      clip_eps: 0.2
      max_grad_norm: 0.5
      entropy_coef: 0.0   # thesis §4.1.2: the entropy bonus for exploration (off here, as CleanRL's)
      kl_coef: 0.0        # thesis §4.1.2: the KL(π_old‖π_θ) penalty that stabilises the update (off here)
runner:
  rollout_steps: 256
  total_steps: 1000000
  report_every: 20480
  eval_episodes: 10
