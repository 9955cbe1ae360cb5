# LNNc in partial mode (the action an input of L like any other); otherwise as lnnc.yaml but for
# the features' degree.
type: LNNc
mode: partial
architecture: mlp
hidden: [64, 64]
num_lagrangians: 1000
polynomial_degree: 1   # measured 2026-12-17 (bench/world_accuracy, a trained agent's CartPole data, seeds 0-4): with degree-2 products the fitted model left the data open-loop on 3 of 5 seeds (state error after 100 steps 35 to 6e6), with the base features on none (0.49-2.9); Pendulum 4.7 against 4.2 (median of 3). Fig. 4.4's Dyna-LNNc-partial results before that date used degree 2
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
