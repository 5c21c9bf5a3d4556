"""Box-constrained QP through qpsolvers, for backends other than the persistent OSQP workspace."""

from __future__ import annotations

import numpy as np

from ..errors import ControlError


class QpsolversBackend:
    """Solves ``min 1/2 x^T H x + c^T x, lb <= x <= ub`` with the qpsolvers backend ``name``."""

    def __init__(self, name: str, n: int):
        import qpsolvers

        if name not in qpsolvers.available_solvers:
            raise ControlError(
                f"QP solver {name!r} is not installed; installed: "
                + ", ".join(sorted(qpsolvers.available_solvers))
            )
        self._solve_qp = qpsolvers.solve_qp
        self.name = name
        self.n = n
        self.status = ""
        self.solved = False  # no convergence report through qpsolvers: the caller checks the box
        self.iterations = 0
        self._x = np.zeros(n)

    def solve(self, H: np.ndarray, c: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
        """Minimiser (n,) of the QP; raises ControlError if the solver fails."""
        try:
            x = self._solve_qp(H, c, lb=lb, ub=ub, solver=self.name, initvals=self._x)
        except Exception as exc:  # each backend raises its own exception types
            raise ControlError(f"QP solver {self.name!r} failed on the IK step: {exc}") from None
        if x is None or not np.all(np.isfinite(x)):
            self.status = "failed"
            raise ControlError(f"QP solver {self.name!r} found no solution to the IK step")
        self.status = "solved"
        self._x = x
        return x
