# Dyna-SINDy on pendulum (the thesis's symbolic baseline, §4.3.3 / Fig. 4.7): Dyna with the SINDy world
# model (configs/agent/world_model/sindy.yaml) and plain PPO (no dreaming); everything else is
# configs/dyna/mlp_pendulum.yaml's, so the two differ in the world model only.
defaults:
  - env: pendulum
  - agent: dyna
  - agent/world_model: sindy
  - agent/model_free_agent: ppo
  - runner: on_policy
  - _self_
seed: 0
env:
  num_envs: 8   # as configs/lbpo/pendulum.yaml
agent:
  num_planning_steps: 800
  planning_batch_size: 32
  capacity: 50000
  model_free_agent:
    gamma: 0.9
    returns: gae
    gae_lambda: 0.95
    normalize_advantages: true
    lr_actor: 1.0e-3
    lr_critic: 1.0e-3
    weight_decay: 0.0
    initial_log_std: -0.5
    updaters:
      - type: Proximal
        num_sgd_iters: 10
        num_minibatches: 8    # minibatches of 128 real rows; an imagined batch gets as many SGD steps
        clip_eps: 0.2
        entropy_coef: 0.0   # thesis §4.1.2: the entropy bonus for exploration (off here: not measured to help)
        kl_coef: 0.0        # thesis §4.1.2: the KL(π_old‖π_θ) penalty that stabilises the update (off here)
runner:
  rollout_steps: 128
  total_steps: 50000
  report_every: 2048
  eval_episodes: 10
