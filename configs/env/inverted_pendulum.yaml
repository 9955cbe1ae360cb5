type: InvertedPendulum-v4
num_envs: 8
