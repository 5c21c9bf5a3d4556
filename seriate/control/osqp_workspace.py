"""A persistent OSQP workspace for the box-constrained QP of one controller.

    minimise 1/2 x^T H x + c^T x   subject to   lb <= x <= ub

with a dense ``H`` (n, n). The sparsity never changes (dense upper triangle of ``H``, ``A = I``),
so OSQP is set up once and each solve only updates ``Px``, ``q``, ``l``, ``u`` and warm-starts
from the previous solution; no setup per call.
"""

from __future__ import annotations

import math

import numpy as np
import osqp
import scipy.sparse as sp

from ..errors import ControlError

_STATUS_NAMES = {s.value: s.name[5:].lower().replace("_", " ") for s in osqp.SolverStatus}
_SETTINGS = dict(
    warm_starting=True,
    verbose=False,
    check_termination=10,  # iterations between termination checks (OSQP's default 25 overshoots)
    scaling=0,  # the IK's data is already in rad and m; Ruiz scaling cost ~2 us a step for nothing
)
_SOLVED = osqp.SolverStatus.OSQP_SOLVED.value
# solved, solved inaccurate, maximum iterations reached: the iterate is usable (then clipped)
_USABLE = (osqp.SolverStatus.OSQP_SOLVED.value, osqp.SolverStatus.OSQP_SOLVED_INACCURATE.value,
           osqp.SolverStatus.OSQP_MAX_ITER_REACHED.value)


class OSQPWorkspace:
    """OSQP set up once for ``n`` variables; :meth:`solve` updates it in place."""

    def __init__(self, n: int, eps: float = 1e-8, max_iter: int = 1000, **settings):
        """``settings``: further OSQP settings, over the ones used here (``_SETTINGS``)."""
        self.n = n
        upper = np.triu(np.ones((n, n))) + np.eye(n)  # positive definite, dense upper pattern
        P = sp.csc_matrix(upper)
        P.sort_indices()
        cols = np.repeat(np.arange(n), np.diff(P.indptr))
        self._flat = P.indices * n + cols  # where each entry of P's data sits in H.ravel()
        self._Px = np.empty(len(self._flat))
        A = sp.identity(n, format="csc")
        self._osqp = osqp.OSQP()
        try:
            self._osqp.setup(
                P, np.zeros(n), A, -np.ones(n), np.ones(n),
                **(_SETTINGS | dict(eps_abs=eps, eps_rel=eps, max_iter=max_iter) | settings),
            )
        except Exception as exc:  # osqp raises ValueError/OSQPException on setup errors
            raise ControlError(f"OSQP setup failed for {n} variables: {exc}") from None
        self._solver = self._osqp._solver  # the C workspace: its Python wrapper adds ~8 us per solve
        self._rho0 = self._solver.get_settings().rho
        self._zeros = np.zeros(n)
        self.status_val = 0
        self.solved = False  # last solve converged to the tolerances

    @property
    def status(self) -> str:
        """OSQP's status of the last solve ("solved", "maximum iterations reached", ...)."""
        return _STATUS_NAMES.get(self.status_val, f"status {self.status_val}")

    def solve(self, H: np.ndarray, c: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
        """Minimiser (n,) of the QP; raises ControlError with OSQP's status if it fails."""
        np.take(H, self._flat, out=self._Px)
        s = self._solver
        if s.update_data_mat(P_x=self._Px, P_i=None, A_x=None, A_i=None) or s.update_data_vec(q=c, l=lb, u=ub):
            raise ControlError("OSQP rejected the IK step's data (non-finite values or lower bounds above upper)")
        s.solve()
        v = s.info.status_val
        if v != _SOLVED:
            # the warm start (or a rho adapted to earlier problems) can stall ADMM on an
            # ill-conditioned step: retry once from a cold start with the initial rho
            s.update_rho(self._rho0)
            s.warm_start(self._zeros, self._zeros)
            s.solve()
            v = s.info.status_val
        self.status_val = v
        self.solved = solved = v == _SOLVED
        if not solved and v not in _USABLE:
            raise ControlError(f"OSQP failed on the IK step: {self.status}")
        x = s.solution.x
        if not solved and not math.isfinite(float(x @ x)):
            raise ControlError(f"OSQP returned a non-finite IK step ({self.status})")
        return x
