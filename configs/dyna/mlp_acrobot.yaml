# Dyna-MLP on Acrobot-v1 (a thesis baseline, §4.3.3): Dyna with the mlp world model (256 units,
# as §4.3.3) and plain PPO (no dreaming); otherwise as configs/lbpo/acrobot.yaml.
defaults:
  - env: acrobot
  - agent: dyna
  - agent/world_model: mlp
  - agent/model_free_agent: ppo
  - runner: on_policy
  - _self_
seed: 0
agent:
  num_planning_steps: 400
  planning_batch_size: 32
  capacity: 200000
  world_model:
    hidden: [256, 256]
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
runner:
  rollout_steps: 64
  total_steps: 200000
  report_every: 8192
  eval_episodes: 10
