"""The Stable-Baselines3 anchor of bench/sac_sps: SB3's SAC at rl-zoo's Pendulum-v1 settings
(learning_rate 1e-3, the rest SB3's defaults: 2 × 256 ReLU, batch 256, buffer 1e6,
learning_starts 100, train_freq 1, one gradient step), one torch and BLAS thread, no evaluation;
env steps per CPU second (user + system), median of runs. Run only where SB3 is installed (never
a project dependency):

    python3 bench/python/sb3_sac_pendulum.py [steps=3000] [runs=3]
"""
import os
import statistics
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import torch  # noqa: E402
from stable_baselines3 import SAC  # noqa: E402

torch.set_num_threads(1)
steps = int(sys.argv[1]) if len(sys.argv) > 1 else 3000
runs = int(sys.argv[2]) if len(sys.argv) > 2 else 3
cpu_rates, wall_rates = [], []
for seed in range(runs):
    model = SAC("MlpPolicy", "Pendulum-v1", learning_rate=1e-3, seed=seed, device="cpu", verbose=0)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    model.learn(total_timesteps=steps)
    cpu_rates.append(steps / (time.process_time() - cpu0))
    wall_rates.append(steps / (time.perf_counter() - wall0))
print(f"SB3 SAC Pendulum-v1: steps/CPU-s {statistics.median(cpu_rates):.1f} steps/wall-s {statistics.median(wall_rates):.1f} "
      f"(median of {runs}, {steps} steps)")
