"""A scenario's springs and dampers as sets of one-dimensional elements (for the multibody models).

Each element i of MODEL.md has a tensor Kᵢ (or Hᵢ) in tub axes. A multibody tool's spring is
one-dimensional (a tendon, a spring-damper between two points), so each element becomes up to three
orthogonal ones whose tensors add up to Kᵢ exactly:

- ``components`` [kx, ky, kz] → three along X, Y, Z;
- ``tensor`` → k along n, plus k_lat along two directions normal to n (when k_lat > 0);
- ``paper`` → the paper's diagonal projections along X, Y, Z.
"""

from __future__ import annotations

import math

import numpy as np


def direction(e: dict) -> np.ndarray:
    if "anchor" in e:
        v = np.asarray(e["anchor"], float) - np.asarray(e["attach"], float)
        return v / np.linalg.norm(v)
    chi = math.radians(e["angle_deg"])
    phi = math.radians(e.get("rotation_deg", 0.0))
    s = e.get("splay", 1.0)
    return np.array([s * math.cos(chi) * math.cos(phi), math.cos(chi) * math.sin(phi), math.sin(chi)])


def _normals(n: np.ndarray):
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def one_dimensional(e: dict, key: str, lateral_key: str):
    """[(coefficient, unit direction)] whose Σ c·e·eᵀ is the element's tensor."""
    axes = np.eye(3)
    if "components" in e:
        return [(float(c), axes[i]) for i, c in enumerate(e["components"]) if c > 0]
    k = float(e[key])
    if e.get("projection", "tensor") == "paper":
        chi = math.radians(e["angle_deg"])
        phi = math.radians(e.get("rotation_deg", 0.0))
        d = (k * math.cos(chi) * math.cos(phi), k * math.cos(chi) * abs(math.sin(phi)),
             k * abs(math.sin(chi)) * math.cos(phi))  # |sin χ|, as the core since fc190da
        return [(c, axes[i]) for i, c in enumerate(d) if c > 0]
    n = direction(e)
    out = [(k, n)] if k > 0 else []
    kl = float(e.get(lateral_key, 0.0))
    if kl > 0:
        t1, t2 = _normals(n)
        out += [(kl, t1), (kl, t2)]
    return out


def machine_elements(d: dict):
    """Springs and dampers of a scenario dict: [(kind, name, attach (3,), coefficient, direction (3,))]."""
    out = []
    for i, e in enumerate(d.get("spring", [])):
        for c, n in one_dimensional(e, "stiffness", "lateral_stiffness"):
            out.append(("spring", e.get("name", f"spring{i}"), np.asarray(e["attach"], float), c, n))
    for i, e in enumerate(d.get("damper", [])):
        for c, n in one_dimensional(e, "damping", "lateral_damping"):
            out.append(("damper", e.get("name", f"damper{i}"), np.asarray(e["attach"], float), c, n))
    return out


def check_tensors(machine) -> float:
    """max |Σ T(r)ᵀ (c e eᵀ) T(r) − A| / |A| (and the same for D): the split must be exact."""
    import sys, os

    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from alt_impl import point_matrix

    d = machine.to_dict()
    A = np.zeros((6, 6))
    D = np.zeros((6, 6))
    for kind, _, r, c, n in machine_elements(d):
        T = point_matrix(r)
        (A if kind == "spring" else D)[:] += c * T.T @ np.outer(n, n) @ T
    mat = machine.matrices()
    return max(np.abs(A - mat.A).max() / np.abs(mat.A).max(), np.abs(D - mat.D).max() / np.abs(mat.D).max())


def drum_mass_properties(d: dict, unbalance_scale: float = 1.0):
    """(m₂, centre of mass c (3,), inertia (3, 3) about the axis point): the balanced drum plus its
    unbalance as a redistribution of the drum's own mass (shared by the MuJoCo and Exudyn models)."""
    drum = d["drum"]
    yd = drum.get("center", 0.0)
    m2 = float(drum["mass"])
    ja, jp = drum["inertia"]["transverse"], drum["inertia"]["polar"]
    first = np.zeros(3)
    I0 = np.diag([ja, jp, ja]).astype(float)
    for u in d.get("unbalance", []):
        U = unbalance_scale * (u["amount"] if "amount" in u else u["mass"] * u["radius"])
        ph = np.radians(u.get("phase_deg", 0.0))
        rho = np.array([np.cos(ph), 0.0, -np.sin(ph)])
        dy = u.get("axial", yd) - yd
        first += U * rho
        I0[0, 1] = I0[1, 0] = I0[0, 1] - U * rho[0] * dy
        I0[1, 2] = I0[2, 1] = I0[1, 2] - U * rho[2] * dy
    return m2, first / m2, I0
