# LBPO on Pendulum-v1 — nothing but a composition (thesis §3.3):
#   Dyna(world_model: LNNc full, model_free_agent: PPO(updaters: [Proximal, Dreaming])).
# The thesis's algorithm (Alg. 3-7): the model is fitted and planned with in full mode (the actor
# inside L, the action nowhere else), imagined rewards and terminations come from its learned
# heads. The tuned values (PPO's from configs/ppo/pendulum.yaml, with 8 environments) differ from
# Table C.1 as listed, with the measurement behind each, in docs/lbpo-recipes.md; Table C.1
# literally is configs/lbpo/thesis/pendulum.yaml. Measured results: docs/results/README.md.
# (The rollout length T is the runner's: one setting for Dyna and PPO.)
defaults:
  - env: pendulum
  - agent: dyna
  - agent/world_model: lnnc
  - agent/model_free_agent: ppo_dreaming
  - runner: on_policy
  - _self_
seed: 0
env:
  num_envs: 8   # measured 2026-12-14 (LBPO then planning with the true reward, 3 seeds): -200 at 16k real steps with 8 envs, 20-27k with 16
agent:
  num_planning_steps: 800
  planning_batch_size: 32
  capacity: 50000
  model_free_agent:
    gamma: 0.9
    returns: gae
    gae_lambda: 0.95
    normalize_advantages: true
    # The critic regresses raw returns (as configs/ppo/pendulum.yaml's): with the environment's own
    # equations as the model, Alg. 9's per-batch standardisation (its scale switching between the
    # real and the imagined batch) let 64-step-rollout policies drift to -250 over 100 episodes;
    # raw returns held them at -162 (docs/results/README.md, "What bounds LBPO's speed").
    standardize_returns: false
    # The proximal rates fall to 0 over the run (one cosine half-period in real steps): the last
    # updates no longer move a policy that balances (measured: seeds 0-9, docs/results).
    lr_schedule: cosine
    lr_actor: 1.0e-3
    lr_critic: 1.0e-3
    weight_decay: 0.0
    initial_log_std: -0.5
    updaters:
      - type: Proximal
        num_sgd_iters: 10
        num_minibatches: 8    # minibatches of 64 real rows; an imagined batch gets as many SGD steps
        clip_eps: 0.2
        entropy_coef: 0.0   # thesis §4.1.2: the entropy bonus for exploration (off here: not measured to help)
        kl_coef: 0.0        # thesis §4.1.2: the KL(π_old‖π_θ) penalty that stabilises the update (off here)
      - type: Dreaming
        lr: 1.0e-4        # the dreaming step bounded by its own learning rate (docs/lbpo-recipes.md: with the actor's 1e-3 the policies collapsed)
        from_imagined: false  # from real states only: with 64-step rollouts, dreaming from imagined ones too drifted (docs/lbpo-recipes.md)
        horizon: 5
        num_sgd_iters: 10
        batch_size: 1024
        action_noise: 0.1
runner:
  # Two PPO updates per 1,024 real steps: with a perfect model 128-step rollouts need 16,384 real
  # steps to -200, 64-step ones 6,144 (docs/results/README.md, "What bounds LBPO's speed").
  rollout_steps: 64
  total_steps: 50000
  report_every: 2048
  eval_episodes: 10
