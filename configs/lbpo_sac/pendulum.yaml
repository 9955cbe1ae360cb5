# LBPO over SAC on Pendulum-v1 — the thesis's "choosing an off-policy method could also help"
# (§4.2.1) as a composition:
#   Dyna(world_model: LNNc full, model_free_agent: SAC(dreaming: the shared dreaming update)).
# As configs/dyna/lnnc_full_sac_pendulum.yaml (LBPO's full-mode LNNc, SAC's squashed mean inside
# its Lagrangian, MBPO-style branches of 5 steps into SAC's model buffer) plus the dreaming
# update: every `dreaming_every` gradient steps SAC's actor climbs the critics' values of the
# states its actions reach through the model, 5 steps deep, from replayed real states. Measured
# on 5 seeds it is behind SAC alone and LNNc-SAC without dreaming (docs/results, "LBPO over SAC"). The
# dreaming step is bounded by its own learning rate as in configs/lbpo/pendulum.yaml (with the
# actor's rate the PPO recipe's policies collapsed, docs/lbpo-recipes.md).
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
    dreaming_every: 50   # gradient steps; measured (docs/results, "LBPO over SAC"): every 250 reached -200 on 4/5 (median 10,240), every 50 on 5/5 (8,192)
    dreaming:
      lr: 1.0e-4
      horizon: 5
      num_sgd_iters: 10
      batch_size: 256
      action_noise: 0.1
      from_imagined: false
runner:
  total_steps: 10000
  train_freq: 1
  report_every: 1000
  eval_episodes: 10
