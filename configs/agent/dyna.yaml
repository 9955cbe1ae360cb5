# Dyna (thesis Alg. 3, 6, 7) with Table C.1's planning defaults; the world model and the
# model-free agent come from the groups agent/world_model and agent/model_free_agent.
type: Dyna
allow_update_from_real: true
num_planning_steps: 800
planning_batch_size: 32
capacity: 50000
# Not in the thesis: plan only while the model beats "velocity unchanged" on the newest real
# transitions (measured: an LNNc fitted worse than that taught PPO imagined returns of -100 while
# the real ones stayed at -1100).
planning_gate: model_beats_constant_velocity
