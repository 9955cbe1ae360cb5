type: CartPole-v1
num_envs: 8
