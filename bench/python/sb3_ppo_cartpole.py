"""The Stable-Baselines3 anchor of bench/ppo_sps: SB3's PPO at rl-zoo's CartPole-v1 settings
(8 environments, n_steps 32, batch 256, 20 epochs, gae_lambda 0.8, gamma 0.98, lr 1e-3,
clip 0.2, ent_coef 0), one torch and BLAS thread, no evaluation; env steps per CPU second
(user + system) and per wall second, median of runs. Run only where SB3 is installed (it is
never a project dependency):

    python3 bench/python/sb3_ppo_cartpole.py [steps=40960] [runs=3]
"""
from sb3_rate import report  # sets the thread counts before torch loads

from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402


def make_model(seed):
    return PPO("MlpPolicy", make_vec_env("CartPole-v1", n_envs=8, seed=seed), n_steps=32, batch_size=256, n_epochs=20,
               gae_lambda=0.8, gamma=0.98, learning_rate=1e-3, clip_range=0.2, ent_coef=0.0, seed=seed, device="cpu", verbose=0)


report("PPO CartPole-v1", make_model, 40960, 3)
