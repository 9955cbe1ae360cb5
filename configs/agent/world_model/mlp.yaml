# Dyna-MLP's world model (thesis Fig. 4.3: a 2x120 ReLU MLP).
type: MLP
hidden: [120, 120]
activation: relu
predicts: next_state
training:
  num_sgd_iters: 300
  batch_size: 256
  lr: 1.0e-3
  lr_reward: 1.0e-3
  weight_decay: 0.0
