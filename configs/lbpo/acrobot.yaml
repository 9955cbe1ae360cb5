# LBPO on Acrobot-v1: Dyna(world_model: LNNc full with RK4 stages as the simulator,
# model_free_agent: PPO(updaters: [Proximal, Dreaming])); §4.3.3 uses 256 hidden units and 1600
# planning steps for Acrobot. Planning uses the learned reward and continue heads; differences
# from Table C.1: docs/lbpo-recipes.md.
defaults:
  - env: acrobot
  - agent: dyna
  - agent/world_model: lnnc
  - agent/model_free_agent: ppo_dreaming
  - runner: on_policy
  - _self_
seed: 0
agent:
  num_planning_steps: 400
  planning_batch_size: 32
  capacity: 200000
  world_model:
    hidden: [256, 256]
    training:
      # 100 SGD steps a fit (the LNNc default 300): the fit was ~70 % of a run's cost, spent in the
      # products of the 256-wide RK4 model; with 100 the runs learned as well and cost half
      # (measured 2026-12-22, seeds 0-4: docs/lbpo-recipes.md, Acrobot).
      num_sgd_iters: 100
  model_free_agent:
    gamma: 0.99
    returns: gae
    gae_lambda: 0.95
    normalize_advantages: true
    lr_actor: 1.0e-3
    lr_critic: 1.0e-3
    weight_decay: 0.0
    updaters:
      - type: Proximal
        num_sgd_iters: 10
        num_minibatches: 3    # minibatches of 341 of the 1,024 real rows; an imagined batch gets as many SGD steps
        clip_eps: 0.2
        entropy_coef: 0.0   # thesis §4.1.2: the entropy bonus for exploration (off here: not measured to help)
        kl_coef: 0.0        # thesis §4.1.2: the KL(π_old‖π_θ) penalty that stabilises the update (off here)
      - type: Dreaming
        lr: 1.0e-4        # the dreaming step bounded by its own learning rate (docs/lbpo-recipes.md: with the actor's 1e-3 the policies collapsed)
        from_imagined: false  # from real states only, as the Pendulum recipe (docs/lbpo-recipes.md, Acrobot)
        horizon: 5
        num_sgd_iters: 5
        batch_size: 1024
        action_noise: 0.1
runner:
  rollout_steps: 64    # 16 × 64 = 1,024 real steps an update, as ppo/acrobot's and the measured protocol's
  total_steps: 200000
  report_every: 8192
  eval_episodes: 10
