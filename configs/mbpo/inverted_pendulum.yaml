# MBPO-style Dyna over SAC on MuJoCo's InvertedPendulum-v4, after MBPO's settings for it (Janner
# et al. 2019: an ensemble of 7, fitted every 250 real steps, 400 rollouts of length 1 per real
# step, 20 SAC gradient steps per real step, 5 % real batches, 15k real steps), with the ensemble
# of configs/mbpo/hopper.yaml at 2 × 200. The pole's fall is a termination the continue head
# learns (cross-entropy, balanced classes). Not yet measured here.
defaults:
  - env: inverted_pendulum
  - agent: dyna
  - runner: off_policy
  - _self_
seed: 0
env:
  num_envs: 1
agent:
  world_update_every: 250
  num_planning_steps: 1
  planning_batch_size: 100000
  capacity: 1000000
  borrow: {reset: false, reward: false, termination: false, time_limit: false}
  branch_length: {from: 1, to: 1}
  planning_gate: always
  world_model:
    type: Ensemble
    members: 7
    bootstrap: true
    step: random_member
    member:
      type: MLP
      hidden: [200, 200]
      training: {num_sgd_iters: 1000, batch_size: 256, lr: 1.0e-3, lr_reward: 1.0e-3, weight_decay: 0.0,
                 continue_loss: cross_entropy, balance_continues: true}
  model_free_agent:
    type: SAC
    lr: 3.0e-4
    learning_starts: 500
    gradient_steps: 20
    real_ratio: 0.05
    model_buffer_size: 400000
runner:
  total_steps: 15000
  train_freq: 1
  report_every: 1000
  eval_episodes: 10
