# LBPO over SAC on Hopper-v4:
#   Dyna(world_model: LNNc with generalised forces, model_free_agent: SAC(dreaming)).
# SAC at configs/sac/hopper.yaml's settings (SB3's defaults, lr 3e-4, 10,000 warm-up steps), the
# model at configs/lbpo/hopper.yaml's (the generalised-force LNNc for contact, §4.3.3's 256 units,
# the data-bounds margin), fitted every 250 real steps with the continue head's balanced
# cross-entropy (Hopper terminates on unhealthy states); branches and dreaming as in
# configs/lbpo_sac/inverted_pendulum.yaml. Not measured yet: the MuJoCo costs are issue #37's.
defaults:
  - env: hopper
  - agent: dyna
  - agent/world_model: lnnc_generalized
  - runner: off_policy
  - _self_
seed: 0
env:
  num_envs: 1
agent:
  world_update_every: 250
  num_planning_steps: 5
  planning_batch_size: 400
  capacity: 1000000
  data_bounds_margin: 0.5
  borrow: {reset: false, reward: false, termination: false, time_limit: false}
  branch_length: {from: 5, to: 5}
  planning_gate: always
  world_model:
    hidden: [256, 256]
    training: {continue_loss: cross_entropy, balance_continues: true}
  model_free_agent:
    type: SAC
    lr: 3.0e-4
    learning_starts: 10000
    gradient_steps: -1
    real_ratio: 0.5
    model_buffer_size: 100000
    dreaming_every: 250   # Pendulum's best was 50 (docs/results); 250 here until the MuJoCo costs are measured
    dreaming:
      lr: 1.0e-4
      horizon: 5
      num_sgd_iters: 10
      batch_size: 256
      chunk_size: 128   # the dreaming tapes of a 12-dimensional generalised-force model, bounded per backward pass
      action_noise: 0.1
      from_imagined: false
runner:
  total_steps: 300000
  train_freq: 1
  report_every: 10000
  eval_episodes: 10
