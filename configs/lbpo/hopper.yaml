# LBPO on MuJoCo's Hopper-v4 — Dyna(world_model: lnnc_generalized, model_free_agent: PPO(updaters: [Proximal, Dreaming])).
# World model: LNNc full in the generalised-force mode (the action inside L and as a learned force B·u, plus a network for non-conservative generalised forces): Hopper's contacts are not Lagrangian (thesis is_generalized).
# §4.3.3: 256 hidden units and 1600 planning steps. PPO's settings are configs/ppo/hopper.yaml's,
# with the same 8 environments, evaluation schedule and real-step budget; imagined rewards and
# terminations come from the model's learned heads. Measured results: docs/results/README.md.
# Measured in Fig. 4.7's protocol (seeds 0-4, 2026-12-25): this recipe reaches 2,000 on 3/5 (median
# 122,880) and keeps it on 1/5 (finals 392-2,505, median 1,157); with the one-step fit (2026-12-24)
# it reached 2,000 on 1/5 and kept it on none. The same algorithm with Dyna-MLP's MLP in place of the LNNc
# (`athletes train lbpo/hopper agent/world_model=mlp ~agent.world_model.integrator`) reaches it on
# 4/5 and keeps it on 3/5. Probed on seeds 0-2 (2026-12-25), neither reached 2,000: the LNNc's
# heads on the base features (`agent.world_model.training.head_features=base`), and rootx left out
# of its features (`agent.world_model.training.drop_invariant_coordinates=true`: the one-step error
# down to the MLP's, 0.17-0.27 of constant velocity's). `athletes world eval RUN --policy-from
# MLP_RUN` (2026-12-25, seeds 0-4): the LNNc's imagined episodes stray and explode within 10-50
# steps on states a little beyond its data, the MLP's do not (docs/results/README.md).
defaults:
  - env: hopper
  - agent: dyna
  - agent/world_model: lnnc_generalized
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
  capacity: 300000
  world_model:
    hidden: [256, 256]       # §4.3.3
    # Semi-implicit Euler over the 0.008 s step, not the simulator's RK4: on the same first 2,048
    # real steps (seed 0) the 100-step fit's loss was 0.66 against 134 with RK4's four stages (M
    # indefinite on 9 % of the rows against 24 %), at a quarter of the cost (one update 22 against
    # 81 CPU-s; measured 2026-12-22, binary 75272d1, docs/lbpo-recipes.md).
    integrator: semi_implicit_euler
    training:
      # 100 SGD steps a fit (the LNNc default 300), as the Acrobot and InvertedPendulum recipes:
      # on the host stages a 300-step fit was 116 of an update's 274 s (2026-12-22, docs/algorithms.md).
      num_sgd_iters: 100
      # A 4-step loss (the model rolled out on its own predictions along the recorded episodes,
      # backpropagated through the rollout, cut where a state leaves the data's widened range) on
      # 64 starts a step instead of the one-step loss on 256 rows. Measured in Fig. 4.7's protocol
      # (seeds 0-4, 2026-12-25, `run.sh hopper_lbpo_rollout`): 2,000 reached on 3/5 against the
      # one-step fit's 1/5, last policies a median 1,157 against 776, 1.13x the CPU time
      # (docs/results/README.md, "LBPO at MuJoCo scale").
      rollout_steps: 4
      batch_size: 64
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
    # configs/ppo/hopper.yaml's linear anneal to 0 over the real steps (CleanRL's anneal_lr), like
    # for like with the PPO arm; the Dreaming updater's own lr below is not scheduled. Fig. 4.7's
    # protocol, seeds 0-4 (2026-12-24): 1/5 reached 2,000, none kept it (finals 446-1,153); with
    # constant rates (2026-12-22, seeds 0-3) 2/4, none kept it (418-1,214). Neither is the thesis's.
    # docs/results/README.md, "LBPO at MuJoCo scale".
    lr_schedule: linear
    lr_min_fraction: 0.0
    updaters:
      - type: Proximal
        num_sgd_iters: 10
        num_minibatches: 32
        clip_eps: 0.2
        max_grad_norm: 0.5
        entropy_coef: 0.0   # thesis §4.1.2: the entropy bonus for exploration (off here, as in configs/ppo/hopper.yaml)
        kl_coef: 0.0        # thesis §4.1.2: the KL(π_old‖π_θ) penalty that stabilises the update (off here)
      - type: Dreaming
        lr: 1.0e-4        # the dreaming step bounded by its own learning rate, as the other LBPO recipes (docs/lbpo-recipes.md)
        from_imagined: false  # from real states only, as the other LBPO recipes; the imagined batch's dreaming was 74 of an update's 274 s
        horizon: 5
        # 5 iterations (Acrobot's), for cost: with RK4 and 10, dreaming from real states was 45 of an
        # update's 81 CPU-s (measured 2026-12-22, binary 75272d1); not measured for learning.
        num_sgd_iters: 5
        batch_size: 1024
        # Measured 2026-12-22 (runner.total_steps=4096, the fit cut to 5 SGD steps): the graph of
        # 1,024 rows' 5 imagined steps through the generalised-force LNNc (second-order jets in 12
        # directions at every RK4 stage) passed 15 GB resident before the first backward; in
        # chunks of 64 rows the run peaked at 2.5 GB. On the host stages (since 75272d1) a row's
        # graph is a few tensors (tests/algorithms/dreaming_memory_test.cpp); the chunks stay as a bound.
        chunk_size: 64
        action_noise: 0.1
runner:
  rollout_steps: 256
  total_steps: 300000
  report_every: 20480
  eval_episodes: 10
