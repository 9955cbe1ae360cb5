# LNNc, generalised-force variant: full mode, the action inside L and also entering as a learned
# input-affine force B·u, plus a generalised-force network. L can then ignore the action and full
# mode collapse toward partial, so this is measured as its own variant, not the default.
type: LNNc
mode: full
architecture: mlp
hidden: [64, 64]
num_lagrangians: 1000
polynomial_degree: 2
raw_angles: true
action_input: both   # the action inside L and as a learned input force B·u
generalized: true    # plus a network for non-conservative generalised forces (Xiao et al., Eq. 11)
mass_regularizer: 1.0e-3
mass_penalty: 10.0   # measured: without it M changed sign on up to 1/3 of the states of an LBPO run and the model fitted worse than constant velocity
training:
  huber_delta: 1.0   # measured: with the squared error full mode's loss blew up (to 5e5) once the actor moved
  num_sgd_iters: 300
  batch_size: 256
  lr: 1.0e-3
  lr_reward: 1.0e-3
  weight_decay: 0.0
