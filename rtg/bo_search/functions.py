"""Standard test functions with known optima, written for *maximisation* and batched ``(n, d) -> (n,)``.

Shipped in the package (not only in the tests) so that benchmarks and users can check a search quickly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["TestFunction", "BRANIN", "HARTMANN3", "neg_branin", "hartmann3"]


def neg_branin(X: np.ndarray) -> np.ndarray:
    """Negated Branin–Hoo function on x1 ∈ [−5, 10], x2 ∈ [0, 15]: (n, 2) -> (n,); maximum −0.397887."""
    X = np.atleast_2d(np.asarray(X, dtype=np.float64))
    x1, x2 = X[:, 0], X[:, 1]
    a, b, c, r, s, t = 1.0, 5.1 / (4 * np.pi**2), 5.0 / np.pi, 6.0, 10.0, 1.0 / (8 * np.pi)
    return -(a * (x2 - b * x1**2 + c * x1 - r) ** 2 + s * (1 - t) * np.cos(x1) + s)


_H3_A = np.array([[3.0, 10, 30], [0.1, 10, 35], [3.0, 10, 30], [0.1, 10, 35]])
_H3_P = 1e-4 * np.array([[3689, 1170, 2673], [4699, 4387, 7470], [1091, 8732, 5547], [381, 5743, 8828]])
_H3_ALPHA = np.array([1.0, 1.2, 3.0, 3.2])


def hartmann3(X: np.ndarray) -> np.ndarray:
    """Hartmann-3 (sign flipped for maximisation) on [0, 1]³: (n, 3) -> (n,); maximum 3.86278."""
    X = np.atleast_2d(np.asarray(X, dtype=np.float64))
    inner = np.sum(_H3_A[None] * (X[:, None, :] - _H3_P[None]) ** 2, axis=2)  # (n, 4)
    return np.exp(-inner) @ _H3_ALPHA


@dataclass(frozen=True)
class TestFunction:
    """A test problem: ``f`` batched (n, d) -> (n,), its bounds (d, 2), maximum value and a maximiser."""

    __test__ = False  # not a pytest class

    name: str
    f: object
    bounds: np.ndarray
    f_max: float
    x_max: np.ndarray


BRANIN = TestFunction("branin", neg_branin, np.array([[-5.0, 10.0], [0.0, 15.0]]), -0.39788735772973816,
                      np.array([np.pi, 2.275]))
HARTMANN3 = TestFunction("hartmann3", hartmann3, np.array([[0.0, 1.0]] * 3), 3.8627797873271558,
                         np.array([0.114614, 0.555649, 0.852547]))
