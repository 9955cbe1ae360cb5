# LNNc in full mode (the actor inside the Lagrangian, the action nowhere else: Table C.1's
# is_generalized: false). Measured on 20k random Pendulum transitions (bench/world_accuracy, with
# the then-default input force B·u): the plain 2-layer softplus Lagrangian with raw + periodic
# angle features and degree-2 products reached a one-step θ̇ RMSE of 3% of the constant-velocity
# predictor's; the block architecture reached 23% in the same budget at 4x the cost, so
# `architecture: mlp` is the default here. The input force is the variant lnnc_generalized.yaml.
type: LNNc
mode: full
architecture: mlp
hidden: [64, 64]
num_lagrangians: 1000
polynomial_degree: 2
raw_angles: true
action_input: lagrangian   # Table C.1 (is_generalized: false): the action only inside L
mass_regularizer: 1.0e-3
mass_penalty: 10.0   # measured: without it M changed sign on up to 1/3 of the states of an LBPO run and the model fitted worse than constant velocity
training:
  huber_delta: 1.0   # measured: with the squared error full mode's loss blew up (to 5e5) once the actor moved
  num_sgd_iters: 300
  batch_size: 256
  lr: 1.0e-3
  lr_reward: 1.0e-3
  weight_decay: 0.0
