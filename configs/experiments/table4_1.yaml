title: "Table 4.1 — batched derivatives: the Hessian and Jacobian of Σ 2x³ − x², B = 256, D = 1000"
description: >-
  Claim T4.1: the batched autograd Hessian is about 2× faster than the functional per-sample one.
  Measured by bench/derivatives (float32, one thread; medians of repeated calls; exact-Hessian check
  first), beside the PyTorch 1.13 figures measured on this machine.
environments:
  - {name: cpu}
arms:
  - {name: derivatives, program: derivatives}
seeds: [0]
sizes:
  - name: ci
    arms:
      - {name: derivatives, overrides: ["--quick"]}
