type: Hopper-v4
num_envs: 8
