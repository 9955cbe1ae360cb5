"""The Stable-Baselines3 anchor of bench/sac_sps: SB3's SAC at rl-zoo's Pendulum-v1 settings
(learning_rate 1e-3, the rest SB3's defaults: 2 × 256 ReLU, batch 256, buffer 1e6,
learning_starts 100, train_freq 1, one gradient step), one torch and BLAS thread, no evaluation;
env steps per CPU second (user + system), median of runs. Run only where SB3 is installed (never
a project dependency):

    python3 bench/python/sb3_sac_pendulum.py [steps=3000] [runs=3]
"""
from sb3_rate import report  # sets the thread counts before torch loads

from stable_baselines3 import SAC  # noqa: E402

report("SAC Pendulum-v1", lambda seed: SAC("MlpPolicy", "Pendulum-v1", learning_rate=1e-3, seed=seed, device="cpu", verbose=0),
       3000, 3)
