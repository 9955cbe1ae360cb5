# LBPO on MuJoCo's InvertedPendulum-v4 — Dyna(world_model: lnnc, model_free_agent: PPO(updaters: [Proximal, Dreaming])).
# World model: LNNc full (the actor inside L, the action nowhere else), as on the classic systems: the cart-pole is Lagrangian apart from the joints' damping.
# §4.3.3: 256 hidden units and 1600 planning steps. PPO's settings are configs/ppo/inverted_pendulum.yaml's,
# with the same 8 environments, evaluation schedule and real-step budget; imagined rewards and
# terminations come from the model's learned heads. Measured results: docs/results/README.md.
defaults:
  - env: inverted_pendulum
  - agent: dyna
  - agent/world_model: lnnc
  - agent/model_free_agent: ppo_dreaming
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
  capacity: 100000
  world_model:
    hidden: [256, 256]       # §4.3.3
    training:
      # 100 SGD steps a fit (the LNNc default 300), as the Acrobot recipe: the fit was 40 % of an
      # update's cost (11 of 28 s per 1,024 real steps, seed 0, 2026-12-22).
      num_sgd_iters: 100
  model_free_agent:
    gamma: 0.99
    returns: gae
    gae_lambda: 0.95
    normalize_advantages: true
    standardize_returns: false
    # The proximal rates fall to 0 over the run (one cosine half-period in real steps), as the
    # Pendulum recipe: with constant rates the policies dipped after solving on three of five seeds
    # and seed 2's last one scored 354; annealed, all five last policies score 1,000 over 100
    # episodes (median steps to 950: 20,480 against 16,384; seeds 0-4, Fig. 4.7's protocol,
    # 2026-12-22, docs/lbpo-recipes.md).
    lr_schedule: cosine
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
        entropy_coef: 0.0   # thesis §4.1.2: the entropy bonus for exploration (off here, as in configs/ppo/inverted_pendulum.yaml)
        kl_coef: 0.0        # thesis §4.1.2: the KL(π_old‖π_θ) penalty that stabilises the update (off here)
      - type: Dreaming
        lr: 1.0e-4        # the dreaming step bounded by its own learning rate, as the Pendulum and Acrobot recipes (docs/lbpo-recipes.md)
        from_imagined: false  # from real states only, as the Pendulum and Acrobot recipes: dreaming on the imagined batch was a quarter of an update's cost
        horizon: 5
        # 5 iterations (Acrobot's and Hopper's; the recipe's before: 10), for cost: Fig. 4.7's
        # protocol, seeds 0-4 (2026-12-24, binary de5936b): 950 on 5/5 at a median 16,384 (10
        # iterations: 20,480), every last policy at 1,000 over 100 episodes (as with 10), 349
        # CPU-s a 49,152-step run against 516 (docs/lbpo-recipes.md).
        num_sgd_iters: 5
        batch_size: 1024
        action_noise: 0.1
runner:
  rollout_steps: 128
  total_steps: 100000
  report_every: 4096
  eval_episodes: 10
