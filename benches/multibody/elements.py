"""A scenario's springs and dampers as sets of one-dimensional elements (for the multibody models).

Each element i of docs/theory.md has a tensor Kᵢ (or Hᵢ) in tub axes. A multibody tool's spring is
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


# ----------------------------------------------------------------------------- the large-motion model
# docs/theory.md, "Gravity and large motion": every element joins the tub point a to a
# world point b (an anchor, or a ± ℓ₀·n on the side away from O), with tension f₀ + k(ℓ − ℓ₀).
# A one-dimensional tool element (tendon, spring-damper) between a and b is that element exactly.
# The two other kinds are potentials on the point's displacement u = p(a) − a in fixed world
# directions (lateral stiffness: the two normals of the drawn direction n₀; components: X, Y, Z); a
# long 1-D element of length L along such a direction t reproduces ½k(u·t)² with a force error
#   k·(|u_⊥|²/(2L)·t + (u·t)·u_⊥/L) + O(k|u|³/L²),  i.e. ≈ |u|/L relative to k|u|,
# and a stiffness error about a static offset u_s of ≈ k·|u_s|/L. With L = LONG = 1e4 m and the
# reference's 46 mm sag that is 5e-6 of the bellows' own force, 6e-7 of the machine's vertical
# stiffness (1500 of 12857 N/m): below 1e-6 of any response, against the 1e-4 agreement sought; the
# static pose moves by k·|u_s|²/(2L)/k_machine ≈ 1e-7 m (measured: 1.6e-8 m in x at L = 1e4 m).
# Rounding of ℓ − L in double at L = 1e4 m is 2e-12 m, 2e-9 of a millimetre amplitude.
LONG = 1.0e4


def world_end(e: dict) -> np.ndarray:
    """b of docs/theory.md: the anchor, or a + ℓ₀·n when n·a ≥ 0, else a − ℓ₀·n."""
    a = np.asarray(e["attach"], float)
    if "anchor" in e:
        return np.asarray(e["anchor"], float)
    if "length" not in e:
        raise ValueError(f"element at {a.tolist()} has no length (the large-motion model needs it)")
    n = direction(e)
    return a + e["length"] * n if n @ a >= 0 else a - e["length"] * n


def large_motion_elements(d: dict, long_length: float = LONG):
    """The scenario's elements as 1-D ones for the large-motion model:
    [(kind "spring"|"damper", name, a (3,), b (3,), coefficient, rest length)], rest length = ℓ₀ − f₀/k
    for axial springs (so that the tension in the drawn configuration is f₀), the drawn length for
    the long auxiliary elements (zero force there), None for dampers."""
    out = []
    axes = np.eye(3)
    for kind, key, lat in (("spring", "stiffness", "lateral_stiffness"), ("damper", "damping", "lateral_damping")):
        for i, e in enumerate(d.get(kind, [])):
            name = e.get("name", f"{kind}{i}")
            a = np.asarray(e["attach"], float)
            if "components" in e:
                for j, c in enumerate(e["components"]):
                    if c > 0:
                        out.append((kind, f"{name} {'xyz'[j]}", a, a + long_length * axes[j], float(c),
                                    long_length if kind == "spring" else None))
                continue
            if e.get("projection", "tensor") == "paper":
                raise ValueError("the paper's projections have no large-motion form")
            c = float(e.get(key, 0.0))
            if c > 0:
                b = world_end(e)
                l0 = float(np.linalg.norm(b - a))
                rest = l0 - float(e.get("preload", 0.0)) / c if kind == "spring" else None
                out.append((kind, name, a, b, c, rest))
            elif kind == "spring" and e.get("preload", 0.0):
                raise ValueError("preload without stiffness")
            cl = float(e.get(lat, 0.0))
            if cl > 0:
                for j, t in enumerate(_normals(direction(e))):
                    out.append((kind, f"{name} lateral {j}", a, a + long_length * t, cl,
                                long_length if kind == "spring" else None))
    return out


def drum_bodies(d: dict, unbalance_scale: float = 1.0):
    """the theory manual's drum as one rigid body on the axis (the drive's prescribed θ): the rest of the drum
    (m₂ − Σμₖ, J_a, J_p at d) plus each unbalance as a point mass μₖ at (x_D + eₖcos φₖ, yₖ,
    z_D − eₖ sin φₖ) (the drum frame at θ = 0), eₖ = Uₖ/μₖ; a single unbalance at y_D given only by
    ``amount`` has μ = m₂. -> (m₂, centre of mass (3,) relative to the axis point d, inertia (3, 3)
    about the centre of mass). ``unbalance_scale`` scales eₖ (0: the balanced drum of q_s)."""
    drum = d["drum"]
    xd, zd = drum.get("axis", [0.0, 0.0])
    yd = float(drum.get("center", 0.0))
    m2 = float(drum["mass"])
    ja, jp = drum["inertia"]["transverse"], drum["inertia"]["polar"]
    unb = d.get("unbalance", [])
    pts = []
    if len(unb) == 1 and "mass" not in unb[0] and unb[0].get("axial", yd) == yd:
        ph = np.radians(unb[0].get("phase_deg", 0.0))
        e = unbalance_scale * float(unb[0]["amount"]) / m2
        pts.append((m2, np.array([e * np.cos(ph), 0.0, -e * np.sin(ph)])))
    else:
        for u in unb:
            mu = float(u["mass"])
            U = float(u["amount"]) if "amount" in u else mu * float(u["radius"])
            ph = np.radians(u.get("phase_deg", 0.0))
            e = unbalance_scale * U / mu
            pts.append((mu, np.array([e * np.cos(ph), u.get("axial", yd) - yd, -e * np.sin(ph)])))
    rest = m2 - sum(mu for mu, _ in pts)
    if rest < -1e-12 * m2:
        raise ValueError("unbalance masses exceed the drum's mass")
    com = sum((mu * c for mu, c in pts), np.zeros(3)) / m2  # the rest sits at the axis point (0)
    I = np.diag([ja, jp, ja]).astype(float) + max(rest, 0.0) * (com @ com * np.eye(3) - np.outer(com, com))
    for mu, c in pts:
        r = c - com
        I += mu * (r @ r * np.eye(3) - np.outer(r, r))
    return m2, com, I


def rotation(q) -> np.ndarray:
    """R = Rx(α)·Ry(β)·Rz(γ) of a pose [x, y, z, α, β, γ]."""
    a, b, g = q[3], q[4], q[5]
    ca, sa, cb, sb, cg, sg = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(g), np.sin(g)
    Rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    Ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    Rz = np.array([[cg, -sg, 0], [sg, cg, 0], [0, 0, 1]])
    return Rx @ Ry @ Rz


def quaternion(q) -> np.ndarray:
    """[w, x, y, z] of R(q) (MuJoCo's order)."""
    a, b, g = q[3] / 2, q[4] / 2, q[5] / 2
    qx = np.array([np.cos(a), np.sin(a), 0, 0])
    qy = np.array([np.cos(b), 0, np.sin(b), 0])
    qz = np.array([np.cos(g), 0, 0, np.sin(g)])

    def mul(p, r):
        w1, x1, y1, z1 = p
        w2, x2, y2, z2 = r
        return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                         w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])

    return mul(mul(qx, qy), qz)


def profile_of(d: dict, speed_end: float | None = None, duration: float | None = None):
    """[(t, ω)] piecewise-linear: the scenario's [operation] profile (rpm → rad/s) or a ramp."""
    if speed_end is not None:
        return [(0.0, 0.0), (float(duration), float(speed_end))]
    return [(float(t), float(r) * np.pi / 30.0) for t, r in d["operation"]["profile"]]


class Profile:
    """θ(t), ω(t), ω̇(t) of a piecewise-linear speed table (held constant after its end)."""

    def __init__(self, table):
        self.t = np.array([p[0] for p in table], float)
        self.w = np.array([p[1] for p in table], float)
        seg = np.diff(self.t)
        self.acc = np.diff(self.w) / np.where(seg > 0, seg, 1.0)
        self.th = np.concatenate([[0.0], np.cumsum(0.5 * (self.w[1:] + self.w[:-1]) * seg)])

    def __call__(self, t):
        if len(self.t) == 1 or t <= self.t[0]:
            return self.w[0] * (t - self.t[0]), self.w[0], 0.0
        if t >= self.t[-1]:
            return self.th[-1] + self.w[-1] * (t - self.t[-1]), self.w[-1], 0.0
        i = int(np.searchsorted(self.t, t, side="right") - 1)
        dt = t - self.t[i]
        return self.th[i] + self.w[i] * dt + 0.5 * self.acc[i] * dt * dt, self.w[i] + self.acc[i] * dt, self.acc[i]


def static_pose(d: dict, long_length: float | None = None, iterations: int = 50):
    """The static pose of the multibody models (NumPy, no tool needed): the minimum of gravity on the
    tub, the balanced drum's rest and its unbalance masses on the axis (``drum_bodies`` with
    eccentricity 0) plus the 1-D springs of ``large_motion_elements`` (the long auxiliary ones
    included, as the tools have them), by Newton with a central-difference Hessian of the analytic
    gradient. -> (pose (6,), max |∂V/∂q|)."""
    g = float(d.get("environment", {}).get("gravity", 0.0))
    xd, zd = d["drum"].get("axis", [0.0, 0.0])
    pd = np.array([xd, d["drum"].get("center", 0.0), zd], float)
    m2, com, _ = drum_bodies(d, 0.0)
    masses = [(float(d["tub"]["mass"]), np.zeros(3)), (m2, pd + com)]
    springs = [(a, b, k, rest) for kind, _, a, b, k, rest in large_motion_elements(d, long_length or LONG)
               if kind == "spring"]

    def dR(q):
        a, b, c_ = q[3], q[4], q[5]
        def rx(t, o):
            c, s = np.cos(t), np.sin(t)
            return np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) if o == 0 else np.array([[0, 0, 0], [0, -s, -c], [0, c, -s]])
        def ry(t, o):
            c, s = np.cos(t), np.sin(t)
            return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]) if o == 0 else np.array([[-s, 0, c], [0, 0, 0], [-c, 0, -s]])
        def rz(t, o):
            c, s = np.cos(t), np.sin(t)
            return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) if o == 0 else np.array([[-s, -c, 0], [c, -s, 0], [0, 0, 0]])
        return (rx(a, 0) @ ry(b, 0) @ rz(c_, 0),
                [rx(a, 1) @ ry(b, 0) @ rz(c_, 0), rx(a, 0) @ ry(b, 1) @ rz(c_, 0), rx(a, 0) @ ry(b, 0) @ rz(c_, 1)])

    def grad(q):
        R, D = dR(q)
        G = np.zeros(6)

        def add(f, a):  # f = ∂V/∂p at the point a
            G[:3] += f
            for j in range(3):
                G[3 + j] += f @ (D[j] @ a)

        for m, c in masses:
            add(np.array([0.0, 0.0, g * m]), c)
        for a, b, k, rest in springs:
            p = q[:3] + R @ a
            ell = np.linalg.norm(b - p)
            add(-k * (ell - rest) * (b - p) / ell, a)
        return G

    q = np.zeros(6)
    for _ in range(iterations):
        f = grad(q)
        H = np.zeros((6, 6))
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = 1e-7
            H[:, j] = (grad(q + dq) - grad(q - dq)) / 2e-7
        step = np.linalg.solve(0.5 * (H + H.T), -f)
        q = q + step * min(1.0, 0.02 / max(np.abs(step).max(), 1e-300))
        if np.abs(step).max() < 1e-15:
            break
    return q, float(np.abs(grad(q)).max())
