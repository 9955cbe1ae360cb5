type: OnPolicy
total_steps: 50000
report_every: 1600
eval_episodes: 10
