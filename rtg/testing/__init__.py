"""Test doubles and reference implementations shared by the tests and the benchmarks.

Nothing here is imported by the library stages. Each module is imported by name (this package imports
nothing on its own, so ``import rtg.testing`` stays cheap):

- :mod:`rtg.testing.synthetic_scenes`: analytic RGB-D scenes with exact masks (discovery without a simulator).
- :mod:`rtg.testing.pybullet_scenes`: a PyBullet client with a sphere, two boxes and a table slab.
- :mod:`rtg.testing.datasets`: synthetic Dex-Net-format HDF5 grasp datasets with a learnable label.
- :mod:`rtg.testing.dynamics`: a point mass and a pendulum for the trajectory optimisers.
- :mod:`rtg.testing.references`: slow by-definition references (local response normalisation).
"""
