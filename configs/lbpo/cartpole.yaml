# LBPO on CartPole-v1: Dyna(world_model: LNNc full, model_free_agent: PPO(updaters: [Proximal, Dreaming])).
# The PPO settings are configs/ppo/cartpole.yaml's; dreaming uses straight-through Gumbel-softmax
# actions through the LNN (physical input one_hot · ±10 N). Planning starts from recorded states
# and uses the learned reward and continue heads; differences from Table C.1: docs/lbpo-recipes.md.
defaults:
  - env: cartpole
  - agent: dyna
  - agent/world_model: lnnc
  - agent/model_free_agent: ppo_dreaming
  - runner: on_policy
  - _self_
seed: 0
agent:
  num_planning_steps: 256
  planning_batch_size: 32
  capacity: 100000
  world_model:
    training:
      # The pole's falls are 1 row in ~20-200: the squared error's head said "continue" everywhere
      # and imagined poles never fell. Measured (docs/results/README.md, CartPole): 64-106 head
      # terminations a report against 6-28, imagined rewards back at the real 1 a step.
      continue_loss: cross_entropy
      balance_continues: true
  model_free_agent:
    gamma: 0.98
    returns: gae
    gae_lambda: 0.8
    normalize_advantages: true
    # The critic regresses raw returns, as configs/ppo/cartpole.yaml's: once a policy balances,
    # every return is ~1/(1-γ) and Alg. 9's per-batch standardisation turns their spread into
    # noise, on a scale that switches between the real and the imagined batch each iteration.
    # Measured with the environment's own equations as the model (cartpole_oracle arms): policies
    # held 475 on 5/5 seeds with raw returns, on 1/5 standardised.
    standardize_returns: false
    lr_actor: 1.0e-3
    lr_critic: 1.0e-3
    weight_decay: 0.0
    updaters:
      - type: Proximal
        num_sgd_iters: 20
        num_minibatches: 1    # the 256 real rows whole; an imagined batch gets as many SGD steps
        clip_eps: 0.2
        entropy_coef: 0.0   # thesis §4.1.2: the entropy bonus for exploration (off here: not measured to help)
        kl_coef: 0.0        # thesis §4.1.2: the KL(π_old‖π_θ) penalty that stabilises the update (off here)
      - type: Dreaming
        lr: 1.0e-4        # the dreaming step bounded by its own learning rate (docs/lbpo-recipes.md: with the actor's 1e-3 the policies collapsed)
        horizon: 5
        num_sgd_iters: 5
        batch_size: 1024
        action_noise: 0.1
runner:
  rollout_steps: 32
  total_steps: 100000
  report_every: 4096
  eval_episodes: 10
