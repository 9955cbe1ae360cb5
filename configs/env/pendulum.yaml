type: Pendulum-v1
num_envs: 32
