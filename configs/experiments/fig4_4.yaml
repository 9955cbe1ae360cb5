title: "Fig. 4.4 — world models: LNNc full vs partial vs MLP vs BlockNet, with and without dreaming"
description: >-
  Claim 4.4 (thesis §4.3.1): with the Lagrangian world model in full mode, Dyna learns Pendulum
  fastest. Every arm is configs/lbpo/pendulum.yaml (Dyna + PPO + Dreaming, the model's learned
  reward and termination heads) with its world-model group swapped (MLP 2×120, BlockNet — the
  thesis's MobileNet-like block network —, LNNc partial, LNNc full) and, in the "-no-dreaming" arms,
  the Dreaming updater dropped. Same environments, budget, evaluation schedule and seeds for all.
environments:
  - {name: pendulum, threshold: -200, overrides: [runner.total_steps=51200, runner.report_every=2048, runner.eval_every=2048]}
arms:
  - {name: MLP-no-dreaming, recipe: "lbpo/{env}", overrides: [agent/world_model=mlp, "~agent.model_free_agent.updaters.1"]}
  - {name: BlockNet-no-dreaming, recipe: "lbpo/{env}", overrides: [agent/world_model=block_net, "~agent.model_free_agent.updaters.1"]}
  - {name: LNNc-partial-no-dreaming, recipe: "lbpo/{env}", overrides: [agent/world_model=lnnc_partial, "~agent.model_free_agent.updaters.1"]}
  - {name: LNNc-full-no-dreaming, recipe: "lbpo/{env}", overrides: ["~agent.model_free_agent.updaters.1"]}
  - {name: MLP, recipe: "lbpo/{env}", overrides: [agent/world_model=mlp]}
  - {name: BlockNet, recipe: "lbpo/{env}", overrides: [agent/world_model=block_net]}
  - {name: LNNc-partial, recipe: "lbpo/{env}", overrides: [agent/world_model=lnnc_partial]}
  - {name: LNNc-full, recipe: "lbpo/{env}"}
seeds: [0, 1, 2, 3, 4]
overrides: [runner.eval_episodes=10]
sizes:
  - {name: ci, seeds: [0], overrides: [runner.total_steps=1024, runner.report_every=1024, runner.eval_every=1024, runner.eval_episodes=2, agent.num_planning_steps=64, agent.world_model.training.num_sgd_iters=5, agent.model_free_agent.updaters.0.num_sgd_iters=2]}
claims:
  - id: "4.4"
    statement: "Without dreaming, LNNc (full) learns Pendulum in the fewest real steps of the four world models"
    arm: LNNc-full-no-dreaming
    against: [MLP-no-dreaming, BlockNet-no-dreaming, LNNc-partial-no-dreaming]
  - id: "4.4 dreaming"
    statement: "With dreaming (LBPO), LNNc (full) is still the fastest world model"
    arm: LNNc-full
    against: [MLP, BlockNet, LNNc-partial]
