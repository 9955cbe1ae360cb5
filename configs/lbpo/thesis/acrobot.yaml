# LBPO on Acrobot-v1 with the thesis's Table C.1, literally: Dyna(world_model: LNNc full,
# model_free_agent: PPO(updaters: [Proximal, Dreaming])). Every value below is Table C.1's unless
# it is marked "Reading" (a choice the thesis leaves open; ../shared/reference/lbpo-algorithm.md §6)
# or "default" (the framework's, where the thesis gives nothing). This is the starting point the
# thesis reports; configs/lbpo/pendulum.yaml is the tuned recipe, and docs/lbpo-recipes.md lists
# every tuned difference with the measurement behind it.
defaults:
  - env: acrobot
  - agent: dyna
  - agent/world_model: lnnc
  - agent/model_free_agent: ppo_dreaming
  - runner: on_policy
  - _self_
seed: 0
env:
  num_envs: 32                  # num_envs
  max_episode_steps: 400        # max_episode_steps (training; evaluation uses Gymnasium's 500)
agent:
  allow_update_from_real: true  # allow_update_from_real
  num_planning_steps: 1600      # §4.3.3: 1600 planning steps for Acrobot
  planning_batch_size: 32       # planning_batch_size
  capacity: 50000               # Reading: the off-policy capacity is total_steps
  planning_gate: always         # Alg. 3 plans every iteration
  borrow: {reward: false, termination: false}  # Alg. 6: the learned reward and continue heads
  world_model:
    mode: full                  # LNNc full: the actor inside L (Fig. 3.1)
    generalized: false          # is_generalized
    action_input: lagrangian    # is_generalized false: the action only inside L, no B·u
    architecture: blocks        # §3.1.3: the MobileNet-like blocks the Lagrangian is built from
    hidden: [256, 256]          # §4.3.3: 256 hidden units for Acrobot
    activation: softplus        # activation_dynamics
    num_lagrangians: 1000       # num_lagrangians
    polynomial_degree: 2        # Reading: the polynomial features' degree
    raw_angles: false           # §4 (lbpo-algorithm.md): networks see sin q and cos q of angles
    dropout: 0.0                # Reading: dropout p (off: the Lagrangian is differentiated)
    se_ratio: 4                 # Reading: squeeze-and-excitation ratio
    mass_regularizer: 1.0e-3    # Reading: εI added to M before it is solved
    mass_penalty: 0.0           # not in the thesis
    world_action: taken         # Reading: the recorded action's value with the actor's gradient
    training:
      num_sgd_iters: 2000       # num_sgd_iters (world)
      batch_size: 256           # batch_size (world)
      lr: 1.0e-4                # lr_dynamics
      lr_reward: 1.0e-4         # lr_reward
      weight_decay: 1.0e-2      # weight_decay
      huber_delta: null         # Alg. 6: the squared error
      reward_hidden: [256, 256]   # §4.3.3: 256 hidden units, ReLU
      learn_reward: true
      learn_continue: true
  model_free_agent:
    gamma: 0.99                 # gamma
    returns: monte_carlo        # Alg. 8: Monte-Carlo returns, standardised (Alg. 9)
    standardize_returns: true   # Alg. 9
    normalize_advantages: false
    actor_hidden: [256, 256]    # §4.3.3: 256 hidden units
    critic_hidden: [256, 256]   # §4.3.3: 256 hidden units
    actor_activation: tanh      # activation_actor
    critic_activation: leaky_relu  # activation_critic: ReLU, leaky (§4.1.2)
    critic_uses_previous_action: true  # Eq. 3.3
    lr_actor: 5.0e-5            # lr_actor
    lr_critic: 1.0e-3           # lr_critic
    weight_decay: 1.0e-2        # weight_decay
    initial_log_std: 0.0        # default
    updaters:
      - type: Proximal
        num_sgd_iters: 30       # num_sgd_iters (agent)
        batch_size: all         # batch_size (agent)
        clip_eps: 0.2           # clip_eps
        entropy_coef: 0.01      # Reading: §4.1.2's "essential" entropy bonus; the thesis gives no coefficient
        kl_coef: 0.01           # Reading: §4.1.2's KL(π_old‖π_θ) penalty; no coefficient given
      - type: Dreaming
        horizon: 5              # Reading: the dreaming horizon H
        num_sgd_iters: 30       # Alg. 4 shares N with Alg. 1/2
        batch_size: all         # and B
        action_noise: 0.1       # Reading: ε, "a small noise value"
runner:
  rollout_steps: 50             # Reading: T = report_every / num_envs
  total_steps: 50000            # total_steps
  report_every: 1600            # report_every
  eval_episodes: 10             # default
