# The thesis's "MobileNet" world model: two residual squeeze-and-excitation blocks.
type: BlockNet
hidden: [64, 64]
dropout: 0.1
training:
  num_sgd_iters: 300
  batch_size: 256
  lr: 1.0e-3
  lr_reward: 1.0e-3
  weight_decay: 0.0
