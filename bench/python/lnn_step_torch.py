"""The Python anchor of bench/lnn_step: one LNN training step in PyTorch (Debian's python3-torch,
never a project dependency) — a 2-layer softplus Lagrangian L(q, q̇), its Hessian by batched
double backward (one reverse pass per input direction, create_graph), q̈ from the Euler–Lagrange
equation, MSE and backward — at the issue's three sizes, float32, one thread; median of runs.

    apt-get install python3-torch && python3 bench/python/lnn_step_torch.py
"""
import statistics
import time

import torch

torch.set_num_threads(1)
torch.manual_seed(0)


def step(net, x, target, n):
    x = x.clone().requires_grad_(True)
    lagrangian = net(x).sum()
    (grad,) = torch.autograd.grad(lagrangian, x, create_graph=True)
    # One reverse pass per input direction (is_grads_batched's vmap measured 9 s at Hopper size).
    rows = [torch.autograd.grad(grad[:, i].sum(), x, create_graph=True)[0] for i in range(2 * n)]
    hessian = torch.stack(rows, 1)  # [B, 2N, 2N]
    mass = hessian[:, n:, n:] + 1e-3 * torch.eye(n)
    coriolis = hessian[:, n:, :n]
    rhs = grad[:, :n] - (coriolis @ x[:, n:].unsqueeze(2)).squeeze(2)
    qdd = torch.linalg.solve(mass, rhs.unsqueeze(2)).squeeze(2)  # a matrix right-hand side: 1.13 mis-shapes a batched vector's gradient
    loss = torch.nn.functional.mse_loss(qdd, target)
    loss.backward()


for name, n, width, rows, runs in [("Pendulum", 1, 64, 256, 50), ("CartPole", 2, 256, 4096, 5), ("Hopper", 6, 256, 4096, 5)]:
    net = torch.nn.Sequential(torch.nn.Linear(2 * n, width), torch.nn.Softplus(), torch.nn.Linear(width, width),
                              torch.nn.Softplus(), torch.nn.Linear(width, 1))
    x, target = torch.randn(rows, 2 * n), torch.randn(rows, n)
    step(net, x, target, n)  # warm-up
    times = []
    for _ in range(runs):
        net.zero_grad()
        start = time.perf_counter()
        step(net, x, target, n)
        times.append(time.perf_counter() - start)
    print(f"{name:9s} N {n} width {width} B {rows}: {1e3 * statistics.median(times):9.3f} ms (median of {runs}), torch {torch.__version__}")
