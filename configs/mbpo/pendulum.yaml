# MBPO-style Dyna over SAC on Pendulum-v1 (Janner et al. 2019), nothing but a composition:
#   Dyna(world_model: Ensemble of MLPs, model_free_agent: SAC(real_ratio 0.05)).
# The ensemble is fitted every 250 real steps on bootstraps of all real data; from real states,
# branched rollouts of 5 steps in it (a random member per row and step) go to SAC's model buffer;
# SAC takes one gradient step per real step on batches that are 5 % real. Rewards come from the
# ensemble's learned head (Pendulum has no terminations). Differences from MBPO: deterministic
# MLP members (not Gaussian), no elite selection; the rollouts' length is fixed (MBPO grows it).
defaults:
  - env: pendulum
  - agent: dyna
  - runner: off_policy
  - _self_
seed: 0
env:
  num_envs: 1
agent:
  world_update_every: 250
  num_planning_steps: 5        # the branch length: imagined steps per planning row
  planning_batch_size: 400     # real start states per fit: 2,000 imagined transitions every 250 real steps
  capacity: 1000000
  borrow: {reset: false, reward: false, termination: false, time_limit: false}
  branch_length: {from: 5, to: 5}
  planning_gate: always
  world_model:
    type: Ensemble
    members: 5
    bootstrap: true
    step: random_member
    member:
      type: MLP
      hidden: [200, 200]
      training: {num_sgd_iters: 500, batch_size: 256, lr: 1.0e-3, lr_reward: 1.0e-3, weight_decay: 0.0}
  model_free_agent:
    type: SAC
    lr: 1.0e-3
    gamma: 0.99
    batch_size: 256
    learning_starts: 250
    gradient_steps: -1
    real_ratio: 0.05
    model_buffer_size: 20000    # the rollouts of the last ten fits
    actor_hidden: [256, 256]
    critic_hidden: [256, 256]
runner:
  total_steps: 10000
  train_freq: 1
  report_every: 1000
  eval_episodes: 10
