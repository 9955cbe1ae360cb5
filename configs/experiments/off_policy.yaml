title: "Off-policy learning on Pendulum — PPO, LBPO, SAC, MBPO-style Dyna over SAC, LBPO's model under SAC, LBPO over SAC"
description: >-
  The thesis's "choosing an off-policy method could also help" (§4.2.1, Chapter 5) measured.
  Like for like: every arm gets 8 environments, an evaluation of 10 episodes every 2,048 real
  steps, 51,200 of them and the same seeds; the model-based arms plan with their models' learned
  reward heads. The off-policy arms take one gradient step per real transition. Recipes:
  configs/{ppo,lbpo,sac,mbpo,lbpo_sac}/pendulum.yaml, configs/dyna/lnnc_full_sac_pendulum.yaml
  (LBPO's full-mode LNNc under SAC, without dreaming; lbpo_sac adds SAC's dreaming update).
environments:
  - {name: pendulum, threshold: -200, overrides: [env.num_envs=8, runner.total_steps=51200, runner.report_every=2048, runner.eval_every=2048]}
arms:
  - {name: PPO, recipe: "ppo/{env}"}
  - {name: LBPO, recipe: "lbpo/{env}"}
  - {name: SAC, recipe: "sac/{env}"}
  - {name: MBPO, recipe: "mbpo/{env}"}
  - {name: LNNc-SAC, recipe: "dyna/lnnc_full_sac_{env}"}
  - {name: LBPO-SAC, recipe: "lbpo_sac/{env}"}
seeds: [0, 1, 2, 3, 4]
overrides: [runner.eval_episodes=10]
sizes:
  - name: ci
    seeds: [0]
    overrides: [runner.total_steps=1024, runner.report_every=1024, runner.eval_every=1024, runner.eval_episodes=1]
    arms:  # the model-based arms' fits and planning cut to a few steps, the off-policy networks small
      - {name: LBPO, overrides: [agent.num_planning_steps=64, agent.world_model.training.num_sgd_iters=5, agent.model_free_agent.updaters.1.num_sgd_iters=1]}
      - {name: SAC, overrides: ["agent.actor_hidden=[32,32]", "agent.critic_hidden=[32,32]", agent.batch_size=32]}
      - {name: MBPO, overrides: [agent.world_update_every=512, agent.world_model.members=2, agent.world_model.member.training.num_sgd_iters=5, "agent.model_free_agent.actor_hidden=[32,32]", "agent.model_free_agent.critic_hidden=[32,32]"]}
      - {name: LNNc-SAC, overrides: [agent.world_update_every=512, agent.world_model.training.num_sgd_iters=5, "agent.model_free_agent.actor_hidden=[32,32]", "agent.model_free_agent.critic_hidden=[32,32]"]}
      - {name: LBPO-SAC, overrides: [agent.world_update_every=512, agent.world_model.training.num_sgd_iters=5, "agent.model_free_agent.actor_hidden=[32,32]", "agent.model_free_agent.critic_hidden=[32,32]", agent.model_free_agent.dreaming_every=512, agent.model_free_agent.dreaming.num_sgd_iters=1]}
claims:
  - id: "off-policy"
    statement: "SAC needs fewer real steps than PPO and LBPO on Pendulum"
    arm: SAC
    against: [PPO, LBPO]
    environments: [pendulum]
  - id: "off-policy LBPO"
    statement: "LBPO's model helps an off-policy agent: LNNc-SAC needs fewer real steps than SAC"
    arm: LNNc-SAC
    against: [SAC]
    environments: [pendulum]
  - id: "LBPO over SAC"
    statement: "dreaming helps an off-policy agent: LBPO-SAC needs fewer real steps than SAC and MBPO-style Dyna"
    arm: LBPO-SAC
    against: [SAC, MBPO]
    environments: [pendulum]
