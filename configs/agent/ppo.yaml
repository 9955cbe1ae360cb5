# PPO as LBPO uses it (thesis Table C.1 where it applies).
type: PPO
gamma: 0.99
returns: monte_carlo
actor_hidden: [64, 64]
critic_hidden: [64, 64]
actor_activation: tanh
critic_activation: leaky_relu
critic_uses_previous_action: true
lr_actor: 5.0e-5
lr_critic: 1.0e-3
weight_decay: 1.0e-2
updaters:
  - type: Proximal
    num_sgd_iters: 30
    batch_size: all
    clip_eps: 0.2
    entropy_coef: 0.0   # thesis §4.1.2: the entropy bonus for exploration (off here: not measured to help)
    kl_coef: 0.0        # thesis §4.1.2: the KL(π_old‖π_θ) penalty that stabilises the update (off here)
