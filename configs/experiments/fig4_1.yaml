title: "Fig. 4.1 — the proximal update, dreaming, and both, over ground-truth dynamics"
description: >-
  Claim 4.1 (thesis §4.2.1): proximal + dreaming beats either alone. The agent update is isolated
  from model error: the world model is the environment's own equations (GroundTruth). Every arm is
  configs/ppo_dreaming/ENV.yaml, so they share the environments, budget, evaluation schedule and
  seeds; "proximal" drops the Dreaming updater, "dreaming" keeps Proximal's critic step but turns
  its actor step off (update_actor: false), "both" is the recipe. Dreaming here knows the true
  dynamics, reward and termination: this is the thesis's agent-update ablation, not a comparison
  with model-free baselines.
environments:
  - {name: cartpole, threshold: 475, overrides: [runner.total_steps=102400, runner.report_every=4096, runner.eval_every=4096]}
  - {name: pendulum, threshold: -200, overrides: [runner.total_steps=102400, runner.report_every=4096, runner.eval_every=4096]}
arms:
  - {name: proximal, recipe: "ppo_dreaming/{env}", overrides: ["~agent.updaters.1"]}
  - {name: dreaming, recipe: "ppo_dreaming/{env}", overrides: [agent.updaters.0.update_actor=false]}
  - {name: both, recipe: "ppo_dreaming/{env}"}
seeds: [0, 1, 2, 3, 4]
overrides: [runner.eval_episodes=10]
sizes:
  - {name: ci, seeds: [0], overrides: [runner.total_steps=2048, runner.report_every=1024, runner.eval_every=1024, runner.eval_episodes=2]}
claims:
  - id: "4.1"
    statement: "Proximal + dreaming reaches the threshold in fewer steps than either update alone (CartPole, Pendulum; ground truth)"
    arm: both
    against: [proximal, dreaming]
