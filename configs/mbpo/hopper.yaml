# MBPO-style Dyna over SAC on MuJoCo's Hopper-v4, after MBPO's Hopper settings (Janner et al.
# 2019; mbrl-lib's mbpo/hopper): an ensemble of 7 MLPs of 4 × 200, fitted every 250 real steps;
# 400 imagined rollouts per real step from real states (100,000 per fit), their length growing
# from 1 to 15 between 20k and 100k real steps; SAC with 20 gradient steps per real step on
# batches that are 5 % real; 125k real steps. Hopper terminates on unhealthy states: the ensemble's
# continue head learns them (cross-entropy, balanced classes). Differences from MBPO:
# deterministic members, no elites, ReLU instead of swish. Not yet measured for learning; its cost
# was (2026-12-24, seed 0 to 8,001 steps): ~145 CPU-s per 1,000 real steps after the warm-up, SAC's
# 20 gradient steps and the ensemble's fits about half each — ~4.9 CPU-hours a 125k-step seed.
defaults:
  - env: hopper
  - agent: dyna
  - runner: off_policy
  - _self_
seed: 0
env:
  num_envs: 1
agent:
  world_update_every: 250
  num_planning_steps: 15
  planning_batch_size: 6667
  capacity: 1000000
  borrow: {reset: false, reward: false, termination: false, time_limit: false}
  branch_length: {from: 1, to: 15, first_iteration: 20000, last_iteration: 100000}
  planning_gate: always
  world_model:
    type: Ensemble
    members: 7
    bootstrap: true
    step: random_member
    member:
      type: MLP
      hidden: [200, 200, 200, 200]
      training: {num_sgd_iters: 1000, batch_size: 256, lr: 1.0e-3, lr_reward: 1.0e-3, weight_decay: 0.0,
                 continue_loss: cross_entropy, balance_continues: true}
  model_free_agent:
    type: SAC
    lr: 3.0e-4
    learning_starts: 5000
    gradient_steps: 20
    real_ratio: 0.05
    model_buffer_size: 400000
runner:
  total_steps: 125000
  train_freq: 1
  report_every: 5000
  eval_episodes: 10
