seed: 3
device: cpu
threads: 1
plugins: []
env:
  type: Hopper-v4
  num_envs: 8
  max_episode_steps: ~
  observation: gymnasium
  autoreset: true
  threads: 1
  frame_skip: 4
  forward_reward_weight: 1.0
  ctrl_cost_weight: 0.001
  healthy_reward: 1.0
  terminate_when_unhealthy: true
  healthy_state_range:
    low: -100.0
    high: 100.0
  healthy_z_range:
    low: 0.7
    high: .inf
  healthy_angle_range:
    low: -0.2
    high: 0.2
  reset_noise_scale: 0.005
  exclude_current_positions_from_observation: true
  model: ""
agent:
  type: Dyna
  world_model:
    type: SINDy
    degree: 2
    threshold: 0.007
    ridge: 5e-05
    ensemble: 20
    max_iterations: 20
    trigonometric: true
    training:
      num_sgd_iters: 300
      batch_size: 256
      lr: 1e-04
      lr_reward: 0.001
      weight_decay: 0.0
      max_grad_norm: 10.0
      learn_reward: true
      learn_continue: true
      continue_loss: squared_error
      balance_continues: false
      reward_hidden: [64, 64]
      normalize: true
      host_kernels: true
      host_predictions: true
      standardize_bounded_features: false
      huber_delta: ~
      precision: float32
  model_free_agent:
    type: PPO
    gamma: 0.99
    returns: gae
    gae_lambda: 0.95
    normalize_advantages: true
    standardize_returns: false
    actor_hidden: [64, 64]
    critic_hidden: [64, 64]
    actor_activation: tanh
    critic_activation: tanh
    critic_uses_previous_action: false
    lr_actor: 3e-04
    lr_critic: 3e-04
    weight_decay: 0.0
    initial_log_std: 0.0
    orthogonal_init: true
    lr_schedule: constant
    cosine_restart_period: ~
    cosine_period_mult: 1.0
    lr_min_fraction: 0.0
    host_kernels: true
    updaters:
      - type: Proximal
        num_sgd_iters: 10
        batch_size: all
        num_minibatches: 32
        clip_eps: 0.2
        entropy_coef: 0.0
        kl_coef: 0.0
        target_kl: ~
        max_grad_norm: 0.5
        update_critic: true
        update_actor: true
        metrics_prefix: ""
  allow_update_from_real: true
  num_planning_steps: 1600
  planning_batch_size: 8
  capacity: 300000
  warmup_iterations: 0
  borrow:
    reward: false
    termination: false
    time_limit: true
    reset: false
  end_outside_bounds: true
  data_bounds_margin: 0.5
  planning_episode_steps: ~
  branch_length: ~
  planning_gate: model_beats_constant_velocity
  guards:
    divergence_truncates: false
    clip_state: false
    clip_bootstrap: false
    bound_reward: false
    continue_needs_terminations: false
    max_disagreement: ~
    disagreement_penalty: 0.0
  trust: ~
  world_update_every: ~
runner:
  type: OnPolicy
  total_steps: 286720
  rollout_steps: 256
  report_every: 20480
  eval_every: 20480
  eval_episodes: 10
  checkpoint_every: ~
  keep_checkpoints: 3
  stop_at_eval_return: ~
  keep_best: true
  progress_bar: true
  progress_interval: 10.0
