"""Benchmarks: one module per ``rtg bench`` subcommand (the library stages hold no benchmark code).

Each module is imported by name by its command in :mod:`rtg._cli` (this package imports nothing on its own,
so ``import rtg.bench`` stays cheap). Only :mod:`rtg._cli` imports this package.

- :mod:`rtg.bench.sim`: ``rtg bench sim`` — render ms/frame, steps/s, reset time.
- :mod:`rtg.bench.detect`: ``rtg bench detect`` — object discovery on seeded scenes.
- :mod:`rtg.bench.bo`: ``rtg bench bo`` — the grasp-search benchmark (trials to 20/10/5 % of the optimum);
  its optional peers in :mod:`rtg.bench.bo_peers`.
- :mod:`rtg.bench.bo_physics`: ``rtg bench bo-physics`` — the benchmark's quality against the hand's
  close-and-lift.
- :mod:`rtg.bench.trajectory`: ``rtg bench trajectory`` — trajectory generators and optimisers; the L-BFGS-B
  shooting baseline in :mod:`rtg.bench.trajectory_shooting`.
- :mod:`rtg.bench.net`: ``rtg bench net`` — GQ-CNN speed against the machine's conv FLOP/s limit.
- :mod:`rtg.bench.dataset`: ``rtg bench dataset`` — dataset generation throughput and label sanity.
- :mod:`rtg.bench.plan`: ``rtg bench plan`` — seconds from files to grasp.
- :mod:`rtg.bench.soak`: ``rtg bench soak`` — many episodes in one process: memory and PyBullet clients.
"""
