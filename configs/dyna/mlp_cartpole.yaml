# Dyna-MLP on cartpole (a thesis baseline): Dyna with the mlp world model and plain PPO (no dreaming);
# otherwise as configs/lbpo/cartpole.yaml.
defaults:
  - env: cartpole
  - agent: dyna
  - agent/world_model: mlp
  - agent/model_free_agent: ppo
  - runner: on_policy
  - _self_
seed: 0
agent:
  num_planning_steps: 256
  planning_batch_size: 32
  capacity: 100000
  world_model:
    training:
      continue_loss: cross_entropy   # as configs/lbpo/cartpole.yaml (why: there)
      balance_continues: true
  model_free_agent:
    gamma: 0.98
    returns: gae
    gae_lambda: 0.8
    normalize_advantages: true
    standardize_returns: false   # as configs/lbpo/cartpole.yaml (why: there)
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
runner:
  rollout_steps: 32
  total_steps: 100000
  report_every: 4096
  eval_episodes: 10
