title: "Fig. 4.2 — equal SGD budgets: is dreaming's gain just more gradient steps?"
description: >-
  Claim 4.2 (thesis §4.2.1): the gain of proximal + dreaming is not just its larger number of SGD
  steps. Pendulum over ground truth (configs/ppo_dreaming/pendulum.yaml): "both" takes 10 proximal
  and 10 dreaming iterations per update; "proximal-2x" drops dreaming and takes 20 proximal
  iterations, the same number of SGD iterations; "proximal" is PPO's 10 alone.
environments:
  - {name: pendulum, threshold: -200, overrides: [runner.total_steps=102400, runner.report_every=4096, runner.eval_every=4096]}
arms:
  - {name: proximal, recipe: "ppo_dreaming/{env}", overrides: ["~agent.updaters.1"]}
  - {name: proximal-2x, recipe: "ppo_dreaming/{env}", overrides: ["~agent.updaters.1", agent.updaters.0.num_sgd_iters=20]}
  - {name: both, recipe: "ppo_dreaming/{env}"}
seeds: [0, 1, 2, 3, 4]
overrides: [runner.eval_episodes=10]
sizes:
  - {name: ci, seeds: [0], overrides: [runner.total_steps=2048, runner.report_every=1024, runner.eval_every=1024, runner.eval_episodes=2]}
claims:
  - id: "4.2"
    statement: "With equal SGD iterations, proximal + dreaming still beats the proximal update alone"
    arm: both
    against: [proximal-2x]
