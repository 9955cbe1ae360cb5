title: "Fig. 4.5 / 4.6 — state and energy error of the world models' imagined trajectories"
description: >-
  Claims 4.5 (LNN rollouts accumulate less state error than the MLP's) and 4.6 (the LNN conserves
  energy: ΔE ≈ the actuator's work), in the thesis's setup, measured by bench/world_accuracy: per
  environment and seed PPO is trained, its stochastic policy collects the models' data, 64
  trajectories of 100 steps of its deterministic policy are recorded in the simulator, and every
  model (2 × 128 units: MLP, BlockNet, LNNc partial, LNNc full with the agent's actor) is rolled out
  open-loop from their first states with the recorded inputs. It prints the median state error at
  steps 10 and 100 and the energy error Σ|ΔE − W| per model beside the simulator's own, and draws
  both curves. The verdicts are read off the printed table.
environments:
  - {name: Pendulum-v1}
  - {name: CartPole-v1}
  - {name: Acrobot-v1}
arms:
  - {name: world_accuracy, program: world_accuracy, args: ["--env", "{env}", "--seeds", "{seeds}", "--iters", "3000", "--out", "{dir}"]}
seeds: [0, 1, 2]
sizes:
  - name: ci
    seeds: [0]
    environments: [Pendulum-v1]
    arms:
      - {name: world_accuracy, overrides: ["--iters", "20", "--train-steps", "2048"]}
