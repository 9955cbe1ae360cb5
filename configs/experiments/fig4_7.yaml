title: "Fig. 4.7 — LBPO vs PPO vs Dyna-MLP vs Dyna-SINDy on Acrobot, InvertedPendulum and Hopper"
description: >-
  Claim 4.7 (thesis §4.3.3): LBPO beats PPO, Dyna-MLP and Dyna-SINDy on Acrobot and Hopper (and not
  necessarily SINDy on InvertedPendulum). Like for like: on each environment every arm gets the
  same number of environments, rollout length, evaluation schedule, real-step budget and seeds;
  the model-based arms plan with their models' learned reward and termination heads (none uses the
  true reward). Recipes: configs/{lbpo,ppo}/ENV.yaml, configs/dyna/{mlp,sindy}_ENV.yaml.
environments:
  - {name: acrobot, threshold: -100, overrides: [env.num_envs=16, runner.rollout_steps=64, runner.total_steps=49152, runner.report_every=8192, runner.eval_every=8192]}
  - {name: inverted_pendulum, threshold: 950, overrides: [env.num_envs=8, runner.total_steps=49152, runner.report_every=4096, runner.eval_every=4096]}
  - {name: hopper, threshold: 2000, overrides: [env.num_envs=8, runner.total_steps=286720, runner.report_every=20480, runner.eval_every=20480]}
arms:
  - {name: LBPO, recipe: "lbpo/{env}"}
  - {name: PPO, recipe: "ppo/{env}"}
  - {name: Dyna-MLP, recipe: "dyna/mlp_{env}"}
  - {name: Dyna-SINDy, recipe: "dyna/sindy_{env}"}
seeds: [0, 1, 2, 3, 4]
overrides: [runner.eval_episodes=10]
sizes:
  - name: ci
    seeds: [0]
    environments: [acrobot, inverted_pendulum]
    overrides: [runner.total_steps=1024, runner.rollout_steps=64, runner.report_every=1024, runner.eval_every=1024, runner.eval_episodes=1]
    arms:  # the model-based arms' fits and planning cut to a few steps
      - {name: LBPO, overrides: [agent.num_planning_steps=64, agent.world_model.training.num_sgd_iters=5, agent.model_free_agent.updaters.1.num_sgd_iters=1]}
      - {name: Dyna-MLP, overrides: [agent.num_planning_steps=64, agent.world_model.training.num_sgd_iters=5]}
      - {name: Dyna-SINDy, overrides: [agent.num_planning_steps=64, agent.world_model.training.num_sgd_iters=5]}
claims:
  - id: "4.7"
    statement: "LBPO needs fewer real steps than PPO, Dyna-MLP and Dyna-SINDy on Acrobot and Hopper"
    arm: LBPO
    against: [PPO, Dyna-MLP, Dyna-SINDy]
    environments: [acrobot, hopper]
  - id: "4.7 InvertedPendulum"
    statement: "On InvertedPendulum LBPO is not faster than Dyna-SINDy (the thesis: SINDy finds the short symbolic solution)"
    arm: Dyna-SINDy
    against: [LBPO]
    environments: [inverted_pendulum]
