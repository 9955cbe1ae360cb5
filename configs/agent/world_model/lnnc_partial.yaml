# LNNc in partial mode (the action an input of L like any other); otherwise as lnnc.yaml.
type: LNNc
mode: partial
architecture: mlp
hidden: [64, 64]
num_lagrangians: 1000
polynomial_degree: 2
raw_angles: true
action_input: lagrangian   # Table C.1 (is_generalized: false): the action only inside L
mass_regularizer: 1.0e-3
mass_penalty: 10.0   # as lnnc.yaml
training:
  huber_delta: 1.0   # as lnnc.yaml
  num_sgd_iters: 300
  batch_size: 256
  lr: 1.0e-3
  lr_reward: 1.0e-3
  weight_decay: 0.0
