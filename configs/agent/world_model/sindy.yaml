# Dyna-SINDy's world model (thesis §4.3.3, Fig. 4.7; after SINDy-RL): x' = x + Θ(x, u) Ξ, Θ the
# monomials up to degree 2 of (sin/cos of angles, other coordinates, velocities, inputs), Ξ by
# STLSQ on 20 bootstrap resamples, their median kept. Defaults after SINDy-RL (λ ≈ 7e-3, α ≈ 5e-5).
# The reward and continue heads train as the other models' (the mlp world model's settings).
type: SINDy
degree: 2
threshold: 7.0e-3
ridge: 5.0e-5
ensemble: 20
training:
  num_sgd_iters: 300
  batch_size: 256
  lr_reward: 1.0e-3
  weight_decay: 0.0
