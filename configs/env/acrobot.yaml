type: Acrobot-v1
num_envs: 16
