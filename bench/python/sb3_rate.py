"""The timing both Stable-Baselines3 anchors share: one torch and BLAS thread, `runs` models
trained for `steps` env steps each, no evaluation; prints the median env steps per CPU second
(user + system) and per wall second on one line that the C++ benches parse ("steps/CPU-s N")."""
import os
import statistics
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def report(name, make_model, default_steps, default_runs):
    """make_model(seed) -> an SB3 model; steps and runs from argv[1:3] or the defaults."""
    import torch

    torch.set_num_threads(1)
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else default_steps
    runs = int(sys.argv[2]) if len(sys.argv) > 2 else default_runs
    cpu_rates, wall_rates = [], []
    for seed in range(runs):
        model = make_model(seed)
        cpu0, wall0 = time.process_time(), time.perf_counter()
        model.learn(total_timesteps=steps)
        cpu_rates.append(steps / (time.process_time() - cpu0))
        wall_rates.append(steps / (time.perf_counter() - wall0))
    print(f"SB3 {name}: steps/CPU-s {statistics.median(cpu_rates):.1f} steps/wall-s {statistics.median(wall_rates):.1f} "
          f"(median of {runs}, {steps} steps)")
