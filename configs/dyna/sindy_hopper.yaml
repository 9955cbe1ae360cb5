# Dyna-SINDy on hopper (the thesis's symbolic baseline, §4.3.3 / Fig. 4.7): Dyna with the SINDy world
# model (configs/agent/world_model/sindy.yaml) and plain PPO (no dreaming); everything else is
# configs/dyna/mlp_hopper.yaml's, so the two differ in the world model only.
defaults:
  - env: hopper
  - agent: dyna
  - agent/world_model: sindy
  - agent/model_free_agent: ppo
  - runner: on_policy
  - _self_
seed: 0
agent:
  num_planning_steps: 1600   # §4.3.3
  planning_batch_size: 8     # one imagined rollout per real environment: 12,800 imagined steps per iteration
  # MuJoCo's states have no natural bounds: imagined episodes end (truncated, bootstrapped) where
  # a state leaves the replay data's range widened by half its extent. Measured without it (seed 0,
  # both models): the first iteration's 1,600-step imagined rollouts overflowed the critic.
  data_bounds_margin: 0.5
  capacity: 300000
  model_free_agent:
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
        entropy_coef: 0.0   # thesis §4.1.2: the entropy bonus for exploration (off here, as in configs/ppo/hopper.yaml)
        kl_coef: 0.0        # thesis §4.1.2: the KL(π_old‖π_θ) penalty that stabilises the update (off here)
runner:
  rollout_steps: 256
  total_steps: 300000
  report_every: 20480
  eval_episodes: 10
