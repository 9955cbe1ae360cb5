# LBPO over SAC on InvertedPendulum-v4:
#   Dyna(world_model: LNNc full, model_free_agent: SAC(dreaming: the shared dreaming update)).
# SAC at configs/sac/inverted_pendulum.yaml's settings (SB3's defaults, lr 3e-4, 1,000 warm-up
# steps), the model at configs/lbpo/inverted_pendulum.yaml's (§4.3.3's 256 units, imagined states
# bounded by the data's range widened by half its extent), fitted every 250 real steps as in
# configs/mbpo/inverted_pendulum.yaml, with the continue head's balanced cross-entropy (the episode
# ends where the pole falls: a rare event in the data). Branches of 5 imagined steps from 400 real
# states per fit fill SAC's model buffer (half of every batch); dreaming as in
# configs/lbpo_sac/pendulum.yaml. Measured (2026-12-24, docs/results/README.md, "LBPO over SAC on
# InvertedPendulum-v4"): it does not learn the task where SAC alone does. On seed 0 an RK4 fit
# diverged at 4,096 real steps and the imagined transitions broke SAC's critics (its loss 1e10);
# with semi-implicit Euler, planning gated and imagined rewards clamped to the data's range
# (bench/sample_efficiency/arms/inverted_pendulum_lbpo_sac_semi_implicit.txt) 950 on 2/5 seeds.
defaults:
  - env: inverted_pendulum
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
  capacity: 100000
  data_bounds_margin: 0.5
  borrow: {reset: false, reward: false, termination: false, time_limit: false}
  branch_length: {from: 5, to: 5}
  planning_gate: always
  world_model:
    hidden: [256, 256]
    # 100 SGD steps a fit, as configs/lbpo/inverted_pendulum.yaml (the LNNc default 300): with 300
    # the RK4 fits every 250 real steps were 90-127 of ~130 CPU-s per 1,000 real steps (binary
    # 793e7b8, seed 0, 2026-12-22); with 100, ~46 CPU-s per 1,000 (binary de5936b, 2026-12-24).
    training: {num_sgd_iters: 100, continue_loss: cross_entropy, balance_continues: true}
  model_free_agent:
    type: SAC
    lr: 3.0e-4
    learning_starts: 1000
    gradient_steps: -1
    real_ratio: 0.5
    model_buffer_size: 20000
    dreaming_every: 250   # Pendulum's best was 50 (docs/results); 250 here until the MuJoCo costs are measured
    dreaming:
      lr: 1.0e-4
      horizon: 5
      num_sgd_iters: 10
      batch_size: 256
      action_noise: 0.1
      from_imagined: false
runner:
  total_steps: 100000
  train_freq: 1
  report_every: 5000
  eval_episodes: 10
