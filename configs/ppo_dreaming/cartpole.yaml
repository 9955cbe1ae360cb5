# PPO + dreaming over GroundTruth dynamics on CartPole-v1 (thesis Fig. 4.1a; straight-through
# Gumbel-softmax actions). Otherwise as configs/ppo/cartpole.yaml.
defaults:
  - env: cartpole
  - agent: ppo
  - runner: on_policy
  - _self_
seed: 0
agent:
  gamma: 0.98
  returns: gae
  gae_lambda: 0.8
  normalize_advantages: true   # measured: without it 0/2 seeds held 475 at 100k steps, with it 3/3
  lr_actor: 1.0e-3
  lr_critic: 1.0e-3
  weight_decay: 0.0
  updaters:
    - type: Proximal
      num_sgd_iters: 20
      batch_size: 256
      clip_eps: 0.2
      entropy_coef: 0.0   # thesis §4.1.2: the entropy bonus for exploration (off here: not measured to help)
      kl_coef: 0.0        # thesis §4.1.2: the KL(π_old‖π_θ) penalty that stabilises the update (off here)
    - type: Dreaming
      world_model: GroundTruth
      horizon: 5
      num_sgd_iters: 5
      batch_size: 1024
      action_noise: 0.1
runner:
  rollout_steps: 32
  total_steps: 100000
  report_every: 4096
  eval_episodes: 10
