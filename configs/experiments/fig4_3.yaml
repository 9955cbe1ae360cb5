title: "Fig. 4.3 — planning steps: more imagined data, better sample efficiency, up to a cap"
description: >-
  Claim 4.3 (thesis §4.2.2): Dyna with a 2×120 ReLU MLP world model on CartPole learns from fewer
  real steps the more it plans, up to a cap. Every arm is configs/dyna/mlp_cartpole.yaml with
  num_planning_steps 0 (PPO on the real data only), 200, 400, 800 and 1600; the planning rewards
  and terminations come from the model's learned heads.
environments:
  - {name: cartpole, threshold: 475, overrides: [env.num_envs=8, runner.total_steps=20480, runner.report_every=1024, runner.eval_every=1024]}
arms:
  - {name: planning-0, recipe: "dyna/mlp_{env}", overrides: [agent.num_planning_steps=0]}
  - {name: planning-200, recipe: "dyna/mlp_{env}", overrides: [agent.num_planning_steps=200]}
  - {name: planning-400, recipe: "dyna/mlp_{env}", overrides: [agent.num_planning_steps=400]}
  - {name: planning-800, recipe: "dyna/mlp_{env}", overrides: [agent.num_planning_steps=800]}
  - {name: planning-1600, recipe: "dyna/mlp_{env}", overrides: [agent.num_planning_steps=1600]}
seeds: [0, 1, 2, 3, 4]
overrides: [runner.eval_episodes=10]
sizes:
  - {name: ci, seeds: [0], overrides: [runner.total_steps=1024, runner.report_every=512, runner.eval_every=512, runner.eval_episodes=2, agent.world_model.training.num_sgd_iters=20]}
claims:
  - id: "4.3"
    statement: "Planning (800 steps) needs fewer real steps than none"
    arm: planning-800
    against: [planning-0]
  - id: "4.3 cap"
    statement: "Beyond a cap more planning stops helping: 1600 planning steps are not better than 800"
    arm: planning-800
    against: [planning-1600]
