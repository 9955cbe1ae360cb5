# An ensemble of five LNNc members (MBPO/PETS style), each the agent/world_model/lnnc.yaml model
# with its own initialisation, fitted on its own bootstrap of the data. An imagined step is taken
# by a member drawn for each row; the members' disagreement (predict()) is what the guards
# `agent.guards.max_disagreement` / `disagreement_penalty` and Dreaming's `max_disagreement` read.
type: Ensemble
members: 5
bootstrap: true
step: random_member
member:
  type: LNNc
  mode: full
  architecture: mlp
  hidden: [64, 64]
  num_lagrangians: 1000
  polynomial_degree: 2
  raw_angles: true
  action_input: lagrangian
  mass_regularizer: 1.0e-3
  mass_penalty: 10.0
  training:
    huber_delta: 1.0
    num_sgd_iters: 300
    batch_size: 256
    lr: 1.0e-3
    lr_reward: 1.0e-3
    weight_decay: 0.0
