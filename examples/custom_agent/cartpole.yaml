# Trains the plugin's agent: athletes train examples/custom_agent/cartpole.yaml
plugins: [build/libsimple_ppo.so]   # relative to this file (or give an absolute path)
seed: 0
env: {type: CartPole-v1, num_envs: 8}
agent: {type: SimplePPO, lr: 0.01, num_iters: 20}
runner: {type: OnPolicy, rollout_steps: 32, total_steps: 20000, report_every: 2048, eval_episodes: 5}
