type: OffPolicy
total_steps: 50000
train_freq: 1       # real steps per environment between updates (SB3's train_freq)
report_every: 1000
eval_episodes: 10
