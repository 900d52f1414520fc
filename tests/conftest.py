import copy
import os

import numpy as np
import pytest

import tubdrum

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def ref():
    """The reference machine."""
    return tubdrum.reference_machine()


@pytest.fixture()
def ref_dict(ref):
    """A fresh deep copy of the reference scenario as nested dicts."""
    return copy.deepcopy(ref.to_dict())


def random_machine_dict(rng: np.random.Generator, n_springs=3, n_dampers=2, n_unb=2, full_inertia=True):
    """A random but valid scenario: full inertia tensor, offset drum, anchors/angles/components."""
    # inertia: R diag(p) R^T with principal moments obeying the triangle inequalities
    p = rng.uniform(1.0, 2.0, 3)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    J = q @ np.diag(p) @ q.T if full_inertia else np.diag(p)
    J = 0.5 * (J + J.T)
    d = {
        "name": "random",
        "tub": {"mass": float(rng.uniform(20, 80)), "inertia": J.tolist()},
        "drum": {
            "mass": float(rng.uniform(0, 20)),
            "inertia": {"transverse": float(rng.uniform(0, 0.5)), "polar": float(rng.uniform(0, 0.8))},
            "axis": rng.uniform(-0.05, 0.05, 2).tolist(),
            "center": float(rng.uniform(-0.1, 0.1)),
        },
        "unbalance": [
            {"amount": float(rng.uniform(0.01, 0.3)), "axial": float(rng.uniform(-0.1, 0.1)),
             "phase_deg": float(rng.uniform(0, 360))}
            for _ in range(n_unb)
        ],
        "spring": [],
        "damper": [],
    }
    for kind, key, n in (("spring", "stiffness", n_springs), ("damper", "damping", n_dampers)):
        for i in range(n):
            attach = rng.uniform(-0.3, 0.3, 3).tolist()
            form = i % 3
            e = {"attach": attach}
            if form == 0:
                e[key] = float(rng.uniform(100, 8000))
                e["anchor"] = (np.array(attach) + rng.uniform(-0.5, 0.5, 3) + [0, 0, 0.6]).tolist()
                e["lateral_" + key] = float(rng.uniform(0, 500))
            elif form == 1:
                e[key] = float(rng.uniform(100, 8000))
                e["angle_deg"] = float(rng.uniform(20, 90))
                e["splay"] = float(rng.choice([-1.0, 1.0]))
                e["rotation_deg"] = float(rng.uniform(-10, 10))
            else:
                e["components"] = rng.uniform(50, 3000, 3).tolist()
            d[kind].append(e)
    return d


@pytest.fixture(autouse=True)
def _close_figures():
    """Every test that plots leaves no figure open (matplotlib keeps them until closed)."""
    yield
    import sys

    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")
