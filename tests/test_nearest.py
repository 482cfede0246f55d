"""trainer.playback.nearest: the grid search finds the exact nearest point (as a brute-force search
does, ties to the lowest index), near the set, far from it and at duplicate points; compiled and
interpreted alike."""
from __future__ import annotations

import json
import os

import numpy as np
import pytest
from scipy.spatial import cKDTree

from robot_models import _jit
from trainer.playback.nearest import PointGrid

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _case(seed: int):
    rng = np.random.default_rng(seed)
    P = np.cumsum(rng.normal(0, 0.002, (1500, 3)), axis=0)  # a wandering path, 2 mm steps
    P[200:230] = P[200]                                       # a hold: 30 copies of one point
    X = P[rng.integers(0, len(P), 800)] + rng.normal(0, 0.003, (800, 3))
    X[:20] += rng.normal(0, 2.0, (20, 3))                     # far from the path (outside the grid)
    X[20] = P[215]                                            # on the duplicates
    return P, X


def _brute(P, X):
    d2 = ((X[:, None, :] - P[None, :, :]) ** 2).sum(axis=2)
    I = d2.argmin(axis=1)  # the first (lowest) index of the minimum
    return np.sqrt(d2[np.arange(len(X)), I]), I


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("cells", [1, 7, 40, 300])
def test_the_grid_finds_the_nearest_point_exactly(seed, cells):
    P, X = _case(seed)
    D, I = PointGrid(P, cells).query(X)
    Db, Ib = _brute(P, X)
    assert np.allclose(D, Db, rtol=0, atol=1e-15) and np.array_equal(I, Ib)
    Dt, It = cKDTree(P).query(X)  # a k-d tree's distances, to the bit
    assert np.array_equal(D, Dt) and np.array_equal(P[I], P[It])
    assert I[20] == 200  # on a point held 30 times: the first of them


def test_a_single_point_and_a_flat_set():
    assert PointGrid(np.array([[1.0, 2.0, 3.0]])).query(np.array([[0.0, 0.0, 0.0]]))[1].tolist() == [0]
    P = np.column_stack([np.linspace(0, 1, 50), np.zeros(50), np.zeros(50)])  # extent 0 in y and z
    D, I = PointGrid(P).query(np.array([[0.51, 0.3, -0.4], [-5.0, 0.0, 0.0]]))
    assert I.tolist() == [25, 0] and D[1] == pytest.approx(5.0)
    with pytest.raises(ValueError):
        PointGrid(np.zeros((0, 3)))


def test_compiled_and_interpreted_searches_agree():
    code = ("import json, sys; sys.path.insert(0, 'tests')\n"
            "from test_nearest import _case\n"
            "from trainer.playback.nearest import PointGrid\n"
            "P, X = _case(5)\n"
            "D, I = PointGrid(P).query(X)\n"
            "print(json.dumps([D.tolist(), I.tolist()]))\n")
    outs = []
    for env in (None, "0"):
        res = _jit.run_child(["-c", code], jit=env, cwd=ROOT, timeout=300)
        assert res.returncode == 0, res.stderr
        outs.append(json.loads(res.stdout.splitlines()[-1]))
    assert outs[0] == outs[1]
