# The Lagrangian world model in full mode under SAC on Pendulum-v1 (LBPO's model with an off-policy
# agent, without dreaming; with it: configs/lbpo_sac/pendulum.yaml):
#   Dyna(world_model: LNNc full, model_free_agent: SAC(real_ratio 0.5)).
# As configs/mbpo/pendulum.yaml but with LBPO's LNNc (agent/world_model/lnnc.yaml, the acting
# policy inside L: SAC's squashed mean) instead of the MLP ensemble.
defaults:
  - env: pendulum
  - agent: dyna
  - agent/world_model: lnnc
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
  borrow: {reset: false, reward: false, termination: false, time_limit: false}
  branch_length: {from: 5, to: 5}
  planning_gate: always
  model_free_agent:
    type: SAC
    lr: 1.0e-3
    gamma: 0.99
    batch_size: 256
    learning_starts: 250
    gradient_steps: -1
    real_ratio: 0.5
    model_buffer_size: 20000
runner:
  total_steps: 10000
  train_freq: 1
  report_every: 1000
  eval_episodes: 10
