"""Exact solution of the IK step's box-constrained QP by a warm-started active set, when it is quick.

    minimise 1/2 x^T H x + c^T x   subject to   lb <= x <= ub,   H positive definite (n, n)

The optimum is the unique x that satisfies the KKT conditions: with the variables split into
those at their lower bound (L), at their upper bound (U) and free (F), x_L = lb_L, x_U = ub_U,
the free part minimises the objective with the others held, lies inside its bounds, and the
gradient ``g = H x + c`` (the bound multipliers) satisfies g_L >= 0 and g_U <= 0. Between two
control steps the set of joints on a bound rarely changes, so the last step's set is a good
guess: this module solves for it (one Cholesky solve, LAPACK ``dposv``), checks the KKT
conditions and, if they fail, moves the offending variables between the sets (the primal-dual
active-set iteration of Hintermueller, Ito & Kunisch 2003) for at most ``max_iter`` iterations.
With no variable on a bound it is the closed-form (unconstrained) Levenberg-Marquardt step. When
it does not settle, the caller solves the QP with its QP solver (OSQP) instead.

A held variable is imposed by a stiff diagonal penalty (``BIG`` times H's largest diagonal
entry): it sits within |g| / BIG of its bound, the free ones are exact to Cholesky precision;
the multipliers are the gradient ``H x + c`` itself (a penalty's ``big (bound - x)`` would be
lost in rounding when they are small, near the target).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg.lapack import dposv

_TOL = 1e-12  # slack of the KKT checks ([rad] for x, cost units for g); the step is clipped after
BIG = 1e10  # stiffness of a held variable, relative to H's largest diagonal entry


class ActiveSetSolver:
    """Solves the box QP of ``n`` variables, remembering the active set between calls."""

    def __init__(self, n: int, max_iter: int):
        self.n = n
        self.max_iter = max_iter
        self.side = [0] * n  # per variable: -1 held at lb, 0 free, +1 held at ub
        self.iterations = 0  # of the last call
        self._rng = range(n)
        self._M = np.empty((n, n))  # H with the held variables' springs, factorised in place
        self._M_T = self._M.T  # Fortran order: LAPACK's, no copy
        self._M_diag = self._M.reshape(-1)[:: n + 1]

    def solve(self, H: np.ndarray, c: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray | None:
        """The minimiser (n,), or None if the active set did not settle (or H is not definite)."""
        x = self.solve_lists(H, np.negative(c).tolist(), lb.tolist(), ub.tolist())
        return None if x is None else np.array(x)

    def solve_lists(self, H: np.ndarray, rhs: list, lo: list, hi: list) -> list | None:
        """The same with ``rhs = -c``, lb, ub and the minimiser as lists of Python floats (the IK
        step's vectors: for a few joints cheaper than numpy calls); H an (n, n) array."""
        side, rng = self.side, self._rng
        big = 0.0
        for k in range(1, self.max_iter + 1):
            held = [i for i in rng if side[i]]
            r = rhs
            np.copyto(self._M, H)
            if held:
                if not big:
                    big = BIG * (1.0 + max(self._M_diag.tolist()))
                r, spring = rhs[:], [0.0] * self.n
                for i in held:  # x_i ~= bound_i through a stiff spring
                    r[i] += big * (lo[i] if side[i] < 0 else hi[i])
                    spring[i] = big
                np.add(self._M_diag, spring, self._M_diag)
            # without a held variable: the closed form, the unconstrained step
            _, x, info = dposv(self._M_T, r, 0, 1)  # lower=0, overwrite_a=1
            if info:
                break
            xl = x.tolist()
            if not math.isfinite(sum(xl)):
                break  # non-finite data: OSQP rejects it with a message
            # the gradient g = H x + c on the held rows: the bounds' multipliers
            gl = np.dot(H, x).tolist() if held else xl
            settled = True
            tol = _TOL
            for i in rng:
                s = side[i]
                if s == 0:
                    if xl[i] < lo[i] - tol:
                        side[i] = -1
                        settled = False
                    elif xl[i] > hi[i] + tol:
                        side[i] = 1
                        settled = False
                elif (gl[i] - rhs[i] < -tol) if s < 0 else (gl[i] - rhs[i] > tol):  # g = H x + c: the bound pulls
                    side[i] = 0
                    settled = False
            if settled:
                self.iterations = k
                return xl
        self.iterations = self.max_iter
        self.side = [0] * self.n  # a fresh guess next time
        return None
