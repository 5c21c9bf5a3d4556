"""Learning of precedence relationships between cell assemblies (section 5.4).

For a satisfied (postsynaptic) CA_i and every other active CA_j, with r_ji = V_j / V_i::

    dw_ji = eta * V_j * (r_ji - w_ji)   if r_ji < 1
    dw_ji = eta * V_j * (-w_ji)         otherwise

A CA that systematically precedes another (and has decayed since it best satisfied the world,
so r_ji < 1) becomes its reliable predecessor, with a weight that reflects the lag; a CA that is
as active as CA_i when CA_i is satisfied (no systematic order) loses its link.
"""

from __future__ import annotations

import numpy as np


def precedence_update(
    W: np.ndarray, V: np.ndarray, satisfied: np.ndarray, active: np.ndarray, eta: float
) -> None:
    """Apply the rule in place. W[j, i] = w_ji (from CA_j to CA_i); V: (m,) activities;
    satisfied, active: (m,) bool masks over the same m assemblies."""
    post = np.flatnonzero(satisfied & (V > 0))
    pre = np.flatnonzero(active)
    if post.size == 0 or pre.size == 0:
        return
    Vj = V[pre][:, None]  # (p, 1)
    r = Vj / V[post][None, :]  # (p, q) r_ji
    block = W[np.ix_(pre, post)]
    dw = np.where(r < 1.0, eta * Vj * (r - block), eta * Vj * (-block))
    dw[pre[:, None] == post[None, :]] = 0.0  # no self-precedence
    W[np.ix_(pre, post)] = block + dw


def read_order(W: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """Order assemblies by their precedence links alone: a before b when w_ab > w_ba.

    The net links D = W - W^T form a directed graph (a -> b where D[a, b] > tol). Links are taken
    strongest first, each one kept unless it closes a cycle with those already kept (a greedy
    feedback-arc set: a fluctuating order loses to a systematic one), and the kept graph is sorted
    topologically from the end, each assembly placed as late as its successors allow (an
    assembly with no predecessor, an accidentally perceived event, then sits just before what it
    precedes, not at the start); among assemblies free at once the one with the smallest net
    outgoing weight goes last. Returns indices into W, first first.
    """
    m = W.shape[0]
    D = W - W.T
    a_idx, b_idx = np.nonzero(D > tol)
    order = np.argsort(-D[a_idx, b_idx], kind="stable")
    reach = np.eye(m, dtype=bool)  # reach[x, y]: y is reachable from x in the kept graph
    kept = np.zeros((m, m), bool)
    for k in order:
        a, b = a_idx[k], b_idx[k]
        if reach[b, a]:
            continue  # would close a cycle
        kept[a, b] = True
        src = reach[:, a]  # everything reaching a now reaches all that b reaches
        reach[np.ix_(src, reach[b])] = True
    balance = D.sum(axis=1)
    outdeg = kept.sum(axis=1)
    done = np.zeros(m, bool)
    out = []
    for _ in range(m):  # from the end: each assembly as late as its successors allow
        free = np.flatnonzero(~done & (outdeg == 0))
        x = int(free[np.argmin(balance[free])])
        out.append(x)
        done[x] = True
        outdeg -= kept[:, x]
    return np.array(out[::-1], int)
