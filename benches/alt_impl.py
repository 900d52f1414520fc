"""What a user would write instead of tubdrum, for benches/compare.py (not a test, not the package).

- NumPy/SciPy: a stacked ``numpy.linalg.solve`` for the unbalance response, ``numpy.linalg.eig`` in
  a loop for Campbell (reused from benches/py_modal.py), ``scipy.integrate.solve_ivp`` (DOP853)
  with a NumPy right-hand side for the run-up.
- numba: a jitted per-speed 6×6 complex Gaussian elimination (partial pivoting), and a jitted
  fixed-step classical RK4 integrator of the same first-order system.

Everything is built from ``m.matrices()`` and the scenario dict only; the equations are the theory manual's.
"""

from __future__ import annotations

import numpy as np


class Model:
    """The matrices and forcing data of a machine, as plain arrays."""

    def __init__(self, machine):
        mat0 = machine.matrices(0.0, 0.0)
        self.M, self.A, self.D = mat0.M, mat0.A, mat0.D
        self.G1 = machine.matrices(1.0, 0.0).G  # G(ω) = ω·G1
        self.Kw = machine.matrices(0.0, 1.0).A - self.A  # K_ω̇
        self.Jp = self.G1[5, 3]
        d = machine.to_dict()
        drum = d["drum"]
        xd, zd = drum.get("axis", [0.0, 0.0])
        yd = drum.get("center", 0.0)
        U, Y, P = [], [], []
        for u in d.get("unbalance", []):
            amount = u["amount"] if "amount" in u else u["mass"] * u["radius"]
            U.append(amount)
            Y.append(u.get("axial", yd))
            P.append(np.radians(u.get("phase_deg", 0.0)))
        self.U, self.phase = np.array(U, float), np.array(P, float)
        self.points = np.array([[xd, y, zd] for y in Y], float).reshape(-1, 3)
        # F(ω) = ω²·F1, F1 = Σ U e^{iφ} [1, 0, i ; p × (1, 0, i)]
        f = np.array([1.0, 0.0, 1j])
        self.F1 = sum(Uk * np.exp(1j * ph) * np.concatenate([f, np.cross(p, f)])
                      for Uk, ph, p in zip(self.U, self.phase, self.points))
        self.Minv = np.linalg.inv(self.M)


def point_matrix(r) -> np.ndarray:
    """T(r) = [I | −[r]×] (3, 6): a tub point's displacement u + ψ × r."""
    x, y, z = r
    return np.array([[1, 0, 0, 0, z, -y], [0, 1, 0, -z, 0, x], [0, 0, 1, y, -x, 0]], float)


# ----------------------------------------------------------------------------- steady state
def numpy_unbalance(mdl: Model, speeds: np.ndarray) -> np.ndarray:
    """(k, 6) complex X: one stacked numpy.linalg.solve of (A − ω²M + iω(ωG1 + D)) X = ω² F1."""
    w = speeds[:, None, None]
    Z = mdl.A - w**2 * mdl.M + 1j * w * (w * mdl.G1 + mdl.D)
    F = (speeds**2)[:, None] * mdl.F1
    return np.linalg.solve(Z, F[:, :, None])[:, :, 0]


def numba_unbalance_fn(parallel: bool = False):
    """A jitted per-speed solve: builds Z and eliminates with partial pivoting; compiled on first use."""
    import numba

    @numba.njit(cache=False, fastmath=False, parallel=parallel)
    def solve(A, M, G1, D, F1, speeds, out):
        n = speeds.shape[0]
        for s in numba.prange(n):
            w = speeds[s]
            Z = np.empty((6, 7), np.complex128)
            for i in range(6):
                for j in range(6):
                    Z[i, j] = complex(A[i, j] - w * w * M[i, j], w * (w * G1[i, j] + D[i, j]))
                Z[i, 6] = w * w * F1[i]
            for k in range(6):
                p = k
                big = abs(Z[k, k])
                for i in range(k + 1, 6):
                    a = abs(Z[i, k])
                    if a > big:
                        big, p = a, i
                if p != k:
                    for j in range(k, 7):
                        Z[k, j], Z[p, j] = Z[p, j], Z[k, j]
                inv = 1.0 / Z[k, k]
                for i in range(k + 1, 6):
                    f = Z[i, k] * inv
                    for j in range(k + 1, 7):
                        Z[i, j] -= f * Z[k, j]
            for i in range(5, -1, -1):
                acc = Z[i, 6]
                for j in range(i + 1, 6):
                    acc -= Z[i, j] * out[s, j]
                out[s, i] = acc / Z[i, i]

    def run(mdl: Model, speeds: np.ndarray) -> np.ndarray:
        out = np.empty((speeds.shape[0], 6), np.complex128)
        solve(mdl.A, mdl.M, mdl.G1, mdl.D, mdl.F1.astype(np.complex128), speeds, out)
        return out

    return run


# ----------------------------------------------------------------------------- run-up
def ramp_kinematics(t, accel):
    """θ, ω, ω̇ of the linear ramp from rest (the reference profile)."""
    return 0.5 * accel * t * t, accel * t, accel


def scipy_runup(mdl: Model, accel: float, t_end: float, t_eval: np.ndarray, rtol: float, atol: float):
    """solve_ivp DOP853 of y = [q, q̇] with a NumPy RHS; returns q at t_eval (k, 6) and nfev."""
    from scipy.integrate import solve_ivp

    Minv, A, D, G1, Kw, Jp = mdl.Minv, mdl.A, mdl.D, mdl.G1, mdl.Kw, mdl.Jp
    U, ph, P = mdl.U, mdl.phase, mdl.points
    B = np.zeros((12, 12))
    B[:6, 6:] = np.eye(6)

    def rhs(t, y):
        th, w, wd = 0.5 * accel * t * t, accel * t, accel
        tk = th + ph
        c, s = np.cos(tk), np.sin(tk)
        fx = U * (w * w * c + wd * s)
        fz = U * (-w * w * s + wd * c)
        f = np.stack([fx, np.zeros_like(fx), fz], axis=1)
        Q = np.concatenate([f.sum(0), np.cross(P, f).sum(0)])
        Q[4] -= Jp * wd
        q, qd = y[:6], y[6:]
        qdd = Minv @ (Q - (w * G1 + D) @ qd - (A + wd * Kw) @ q)
        return np.concatenate([qd, qdd])

    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(12), method="DOP853", t_eval=t_eval, rtol=rtol, atol=atol)
    return sol.y[:6].T, sol.nfev


def numba_rk4_fn():
    """A jitted fixed-step classical RK4 of the same system (constant ramp), sampling every ``every`` steps."""
    import numba

    @numba.njit(cache=False)
    def rhs(t, y, accel, Minv, A, D, G1, Kw, Jp, U, ph, P, Q, r, out):
        th = 0.5 * accel * t * t
        w = accel * t
        wd = accel
        for i in range(6):
            Q[i] = 0.0
        for k in range(U.shape[0]):
            c = np.cos(th + ph[k])
            s = np.sin(th + ph[k])
            fx = U[k] * (w * w * c + wd * s)
            fz = U[k] * (-w * w * s + wd * c)
            px, py, pz = P[k, 0], P[k, 1], P[k, 2]
            Q[0] += fx
            Q[2] += fz
            Q[3] += py * fz
            Q[4] += pz * fx - px * fz
            Q[5] += -py * fx
        Q[4] -= Jp * wd
        for i in range(6):
            acc = Q[i]
            for j in range(6):
                acc -= (w * G1[i, j] + D[i, j]) * y[6 + j] + (A[i, j] + wd * Kw[i, j]) * y[j]
            r[i] = acc
        for i in range(6):
            out[i] = y[6 + i]
            acc = 0.0
            for j in range(6):
                acc += Minv[i, j] * r[j]
            out[6 + i] = acc

    @numba.njit(cache=False)
    def integrate(n_steps, h, every, accel, Minv, A, D, G1, Kw, Jp, U, ph, P):
        y = np.zeros(12)
        k1, k2, k3, k4, tmp = np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(12)
        Q, r = np.empty(6), np.empty(6)
        out = np.zeros((n_steps // every + 1, 6))
        for i in range(n_steps):
            t = i * h
            rhs(t, y, accel, Minv, A, D, G1, Kw, Jp, U, ph, P, Q, r, k1)
            for j in range(12):
                tmp[j] = y[j] + 0.5 * h * k1[j]
            rhs(t + 0.5 * h, tmp, accel, Minv, A, D, G1, Kw, Jp, U, ph, P, Q, r, k2)
            for j in range(12):
                tmp[j] = y[j] + 0.5 * h * k2[j]
            rhs(t + 0.5 * h, tmp, accel, Minv, A, D, G1, Kw, Jp, U, ph, P, Q, r, k3)
            for j in range(12):
                tmp[j] = y[j] + h * k3[j]
            rhs(t + h, tmp, accel, Minv, A, D, G1, Kw, Jp, U, ph, P, Q, r, k4)
            for j in range(12):
                y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
            if (i + 1) % every == 0:
                for j in range(6):
                    out[(i + 1) // every, j] = y[j]
        return out

    def run(mdl: Model, accel: float, t_end: float, sample_dt: float, substeps: int) -> np.ndarray:
        n_samples = int(round(t_end / sample_dt))
        h = sample_dt / substeps
        return integrate(n_samples * substeps, h, substeps, accel, mdl.Minv, mdl.A, mdl.D, mdl.G1, mdl.Kw,
                         mdl.Jp, mdl.U, mdl.phase, mdl.points)

    return run
