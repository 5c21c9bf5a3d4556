"""Precedence across a long lag (5.4): a step on another subnetwork ~13 s after the last one.

The narrated demonstration's caretaker stands still ~13 s between a nest by one hand and the other
hand's next grasp (its long put sentence, then its look sentence). By then the nest's CA has
decayed (eq. 14) below theta_active, the states' threshold; the rule of 5.4 is graded in the
predecessor's activity, so it still gives a (weak) link, and the order of the two steps is kept
(docs/speech.md, "Gaze off"). Cut off at theta_active, no link was learnt either way and the
next move's chain was read inside the one before.
"""

import numpy as np

from seriate.model.assemblies import CellAssemblies
from seriate.model.config import AssemblyConfig
from seriate.model.precedence import read_order


def test_a_predecessor_decayed_below_theta_active_still_precedes():
    cfg = AssemblyConfig()
    ca = CellAssemblies(cfg, 2)  # object 0: the first hand's stack, object 1: the other hand
    pos = np.array([[0.0, 0.3, 0.8], [0.5, 0.3, 0.8]])
    net = np.array([0, 1])
    V_F = np.array([[0.7, 0.65, 0.55, 0.68, 0.5], [0.75, 0.65, 0.55, 0.68, 0.5]])
    drive, still = V_F * V_F, np.zeros((2, 5))
    nest = ca.add(np.array([True, False]), drive, V_F, pos[0], "nest", 0.0)
    for _ in range(15):  # the focus on the nest
        ca.satisfaction(net, pos, drive, np.array([True, False]))
        ca.update(V_F, still)
    lag = round(13.4 / cfg.tick)  # the caretaker's pause: nothing of either CA in the focus
    for _ in range(lag):
        ca.satisfaction(net, pos, drive, np.array([False, False]))
        ca.update(V_F, still)
    assert 0 < ca.V[nest] < cfg.theta_active  # silent by the states' threshold
    grasp = ca.add(np.array([False, True]), drive, V_F, pos[1], "grasp", 13.9)
    for _ in range(15):  # the other hand's grasp, maximally satisfied
        ca.satisfaction(net, pos, drive, np.array([False, True]))
        ca.update(V_F, still)
    W = ca.W_P[:2, :2]
    assert W[nest, grasp] > 0 and W[grasp, nest] == 0
    assert read_order(W).tolist() == [nest, grasp]
