"""The Stable-Baselines3 anchor of bench/ppo_sps: SB3's PPO at rl-zoo's CartPole-v1 settings
(8 environments, n_steps 32, batch 256, 20 epochs, gae_lambda 0.8, gamma 0.98, lr 1e-3,
clip 0.2, ent_coef 0), one torch and BLAS thread, no evaluation; env steps per CPU second
(user + system) and per wall second, median of runs. Run only where SB3 is installed (it is
never a project dependency):

    python3 bench/python/sb3_ppo_cartpole.py [steps=40960] [runs=3]
"""
import os
import statistics
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import torch  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402

torch.set_num_threads(1)
steps = int(sys.argv[1]) if len(sys.argv) > 1 else 40960
runs = int(sys.argv[2]) if len(sys.argv) > 2 else 3
cpu_rates, wall_rates = [], []
for seed in range(runs):
    env = make_vec_env("CartPole-v1", n_envs=8, seed=seed)
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=256, n_epochs=20, gae_lambda=0.8, gamma=0.98,
                learning_rate=1e-3, clip_range=0.2, ent_coef=0.0, seed=seed, device="cpu", verbose=0)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    model.learn(total_timesteps=steps)
    cpu_rates.append(steps / (time.process_time() - cpu0))
    wall_rates.append(steps / (time.perf_counter() - wall0))
print(f"SB3 PPO CartPole-v1: steps/CPU-s {statistics.median(cpu_rates):.0f} steps/wall-s {statistics.median(wall_rates):.0f} "
      f"(median of {runs}, {steps} steps)")
