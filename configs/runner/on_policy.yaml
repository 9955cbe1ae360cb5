type: OnPolicy
total_steps: 50000
rollout_steps: 50   # T: real steps per environment between updates (Table C.1); the collector's, set once
report_every: 1600
eval_episodes: 10
