# LNNc in partial mode (the action an input of L like any other); otherwise as lnnc.yaml.
type: LNNc
mode: partial
architecture: mlp
hidden: [64, 64]
num_lagrangians: 1000
polynomial_degree: 2
raw_angles: true
action_input: both
mass_regularizer: 1.0e-3
training:
  num_sgd_iters: 300
  batch_size: 256
  lr: 1.0e-3
  lr_reward: 1.0e-3
  weight_decay: 0.0
