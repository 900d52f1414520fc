"""An independent reference for the theory manual's large-motion model ("Large motion, gravity and nonlinear
elements"), derived with sympy from the Lagrangian. It knows nothing of the Rust code; tests and the
multibody benches import it.

Coordinates: pose q = [x, y, z, α, β, γ] (position of O in W, finite Cardan angles with
R = Rx(α)·Ry(β)·Rz(γ), tub → world), rates q̇ = d/dt of those, and the rheonomic drum angle θ(t)
relative to the tub with ω = θ̇, ω̇ = θ̈.

Lagrange's equations are linear in T, V and the Rayleigh function, so each body and each element is a
small *template* derived once and lambdified once (module-level cache), then summed numerically:

- a point mass μ at the tub-fixed point c(θ) = (c_x + e·cos(θ+φ), c_y, c_z − e·sin(θ+φ)):
  T = ½μ|d/dt(r + R·c)|², V = μ·g·(r + R·c)_z (the tub's translation: c = 0; the rest of the drum:
  c = d, e = 0; unbalance k: c = (x_D, y_k, z_D), e = e_k, φ = φ_k);
- a rigid rotational inertia J (tub axes) turning at Ω + s·ω·e_y: T = ½(Ω + sωe_y)ᵀJ(Ω + sωe_y), with
  Ω from skew(Ω) = RᵀṘ (not from the theory manual's formula, which a test compares with it); the tub: J₁,
  s = 0; the drum: diag(J_a, J_p, J_a), s = 1 (axisymmetric, so constant in tub axes);
- axial spring: V = f₀(ℓ − ℓ₀) + ½k(ℓ − ℓ₀)², ℓ = |b − p(a)|, so that −∂V/∂p = (f₀ + k(ℓ − ℓ₀))·ê;
- shear (lateral stiffness): V = ½k_lat|(I − n₀n₀ᵀ)(p(a) − a)|²;
- components: V = ½Σkᵢ(p(a) − a)ᵢ² (W axes);
- dashpot: Rayleigh function ½h·ℓ̇² (generalized force −∂/∂q̇ = h·ℓ̇·(∂ℓ/∂p)ᵀ… = J_pᵀ(h·ℓ̇·ê): the
  virtual work of the force h·ℓ̇·ê on the tub); lateral damping ½h_lat|(I − n₀n₀ᵀ)ṗ|²; components
  damper ½Σhᵢṗᵢ².

For each body template the contribution to Lagrange's equations is
  d/dt ∂T/∂q̇ − ∂T/∂q + ∂V/∂q = M_c·q̈ + h_c,
  M_c = ∂²T/∂q̇², h_c = (∂²T/∂q̇∂q)·q̇ + (∂²T/∂q̇∂θ)·ω + (∂²T/∂q̇∂ω)·ω̇ − ∂T/∂q + ∂V/∂q,
and the equation of the prescribed coordinate θ gives the drive torque
  τ = ∂²T/∂ω∂q̇·q̈ + ∂²T/∂ω∂q·q̇ + ∂²T/∂ω∂θ·ω + ∂²T/∂ω²·ω̇ − ∂T/∂θ + ∂V/∂θ
(the torque the drive applies to the drum about its axis, its reaction acting on the tub).
"""

from __future__ import annotations

import functools
import math

import numpy as np

try:  # the machine builders below need no sympy (the multibody benches use them)
    import sympy as sp

    _Q = sp.symbols("x y z al be ga", real=True)
    _QD = sp.symbols("xd yd zd ald bed gad", real=True)
    _TH, _W, _WD, _G = sp.symbols("th w wd g", real=True)
except ImportError:  # pragma: no cover
    sp = None


def _rot_sym(al, be, ga):
    c, s = sp.cos, sp.sin
    Rx = sp.Matrix([[1, 0, 0], [0, c(al), -s(al)], [0, s(al), c(al)]])
    Ry = sp.Matrix([[c(be), 0, s(be)], [0, 1, 0], [-s(be), 0, c(be)]])
    Rz = sp.Matrix([[c(ga), -s(ga), 0], [s(ga), c(ga), 0], [0, 0, 1]])
    return Rx * Ry * Rz


def _kin():
    r = sp.Matrix(_Q[:3])
    R = _rot_sym(*_Q[3:])
    Rd = sum((R.diff(a) * ad for a, ad in zip(_Q[3:], _QD[3:])), sp.zeros(3, 3))
    W = R.T * Rd
    Om = sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])
    return r, R, Rd, Om


def _body_terms(T, V):
    """(M_c, h_c, drive-torque row ∂²T/∂ω∂q̇, drive-torque rest) of one body template."""
    q, qd = sp.Matrix(_Q), sp.Matrix(_QD)
    p = sp.Matrix([T.diff(v) for v in _QD])
    M = p.jacobian(qd)
    h = p.jacobian(q) * qd + p.diff(_TH) * _W + p.diff(_W) * _WD - sp.Matrix([T.diff(v) for v in _Q]) \
        + sp.Matrix([V.diff(v) for v in _Q])
    pw = T.diff(_W)
    tau_row = sp.Matrix([[pw.diff(v) for v in _QD]])
    tau_rest = (sp.Matrix([[pw.diff(v) for v in _Q]]) * qd)[0] + pw.diff(_TH) * _W + pw.diff(_W) * _WD \
        - T.diff(_TH) + V.diff(_TH)
    return M, h, tau_row, tau_rest


@functools.lru_cache(maxsize=None)
def _templates():
    r, R, Rd, Om = _kin()
    state = list(_Q) + list(_QD) + [_TH, _W, _WD, _G]
    out = {}
    # point mass on the tub or on the drum
    mu, cx, cy, cz, e, ph = sp.symbols("mu cx cy cz e ph", real=True)
    c = sp.Matrix([cx + e * sp.cos(_TH + ph), cy, cz - e * sp.sin(_TH + ph)])
    pos = r + R * c
    vel = sp.Matrix(_QD[:3]) + Rd * c + R * c.diff(_TH) * _W
    T = sp.Rational(1, 2) * mu * (vel.T * vel)[0]
    V = mu * _G * pos[2]
    pars = [mu, cx, cy, cz, e, ph]
    terms = _body_terms(T, V)
    out["point"] = sp.lambdify(state + pars, list(terms), modules="numpy", cse=True)
    out["point_TV"] = sp.lambdify(state + pars, [T, V], modules="numpy", cse=True)
    # rotational inertia (tub: s = 0; drum: s = 1)
    J = sp.symbols("J00 J01 J02 J11 J12 J22", real=True)
    s = sp.Symbol("s", real=True)
    Jm = sp.Matrix([[J[0], J[1], J[2]], [J[1], J[3], J[4]], [J[2], J[4], J[5]]])
    Omd = Om + sp.Matrix([0, s * _W, 0])
    T = sp.Rational(1, 2) * (Omd.T * Jm * Omd)[0]
    terms = _body_terms(T, sp.Integer(0))
    out["rot"] = sp.lambdify(state + list(J) + [s], list(terms), modules="numpy", cse=True)
    out["rot_TV"] = sp.lambdify(state + list(J) + [s], [T, sp.Integer(0)], modules="numpy", cse=True)
    out["omega"] = sp.lambdify(list(_Q) + list(_QD), list(Om), modules="numpy", cse=True)
    # elements: generalized forces Q = −∂V/∂q − ∂F/∂q̇ and the potential V
    a = sp.Matrix(sp.symbols("a0 a1 a2", real=True))
    b = sp.Matrix(sp.symbols("b0 b1 b2", real=True))
    n0 = sp.Matrix(sp.symbols("n0 n1 n2", real=True))
    kk = sp.Matrix(sp.symbols("k0 k1 k2", real=True))
    k, f0, l0 = sp.symbols("k f0 l0", real=True)
    pa = r + R * a
    u = pa - a
    qv = sp.Matrix(_Q)
    Jp = pa.jacobian(qv)
    pdot = Jp * sp.Matrix(_QD)
    el = sp.sqrt(((b - pa).T * (b - pa))[0])
    P = sp.eye(3) - n0 * n0.T
    gen = lambda V: -sp.Matrix([V.diff(v) for v in _Q])
    genR = lambda F: -sp.Matrix([F.diff(v) for v in _QD])
    geo = list(_Q) + list(_QD)
    Vs = f0 * (el - l0) + sp.Rational(1, 2) * k * (el - l0) ** 2
    out["spring"] = sp.lambdify(geo + list(a) + list(b) + [k, f0, l0], [gen(Vs), Vs, el], modules="numpy", cse=True)
    Vl = sp.Rational(1, 2) * k * ((P * u).T * (P * u))[0]
    out["shear"] = sp.lambdify(geo + list(a) + list(n0) + [k], [gen(Vl), Vl], modules="numpy", cse=True)
    Vc = sp.Rational(1, 2) * sum(kk[i] * u[i] ** 2 for i in range(3))
    out["comp"] = sp.lambdify(geo + list(a) + list(kk), [gen(Vc), Vc], modules="numpy", cse=True)
    eld = (sp.Matrix([[el.diff(v) for v in _Q]]) * sp.Matrix(_QD))[0]
    Fd = sp.Rational(1, 2) * k * eld ** 2
    out["dashpot"] = sp.lambdify(geo + list(a) + list(b) + [k], [genR(Fd), 2 * Fd], modules="numpy", cse=True)
    Fl = sp.Rational(1, 2) * k * ((P * pdot).T * (P * pdot))[0]
    out["latdamp"] = sp.lambdify(geo + list(a) + list(n0) + [k], [genR(Fl), 2 * Fl], modules="numpy", cse=True)
    Fc = sp.Rational(1, 2) * sum(kk[i] * pdot[i] ** 2 for i in range(3))
    out["compdamp"] = sp.lambdify(geo + list(a) + list(kk), [genR(Fc), 2 * Fc], modules="numpy", cse=True)
    out["point_pos"] = sp.lambdify(list(_Q) + list(a), list(pa), modules="numpy", cse=True)
    out["point_jac"] = sp.lambdify(list(_Q) + list(a), Jp, modules="numpy", cse=True)
    return out


def omega_body(pose, rate):
    """Ω in tub axes from skew(Ω) = RᵀṘ (sympy)."""
    return np.array(_templates()["omega"](*pose, *rate), float)


# --------------------------------------------------------------------------- the machine's data
def _direction(e):
    if "anchor" in e:
        v = np.asarray(e["anchor"], float) - np.asarray(e["attach"], float)
        return v / np.linalg.norm(v)
    chi = math.radians(e["angle_deg"])
    phi = math.radians(e.get("rotation_deg", 0.0))
    s = e.get("splay", 1.0)
    return np.array([s * math.cos(chi) * math.cos(phi), math.cos(chi) * math.sin(phi), math.sin(chi)])


def world_end(e, default_length=None):
    """docs/theory.md: b = anchor, or a + ℓ₀·n when n·a ≥ 0, else a − ℓ₀·n."""
    a = np.asarray(e["attach"], float)
    if "anchor" in e:
        return np.asarray(e["anchor"], float)
    n = _direction(e)
    l0 = e.get("length", default_length)
    if l0 is None:
        raise ValueError("element without length")
    return a + l0 * n if n @ a >= 0 else a - l0 * n


class Reference:
    """The large-motion model of a scenario dict, from the sympy templates.

    ``default_length`` supplies ℓ₀ for angle-form elements that have none (the linear-limit check
    against a binding without the ``length`` field)."""

    def __init__(self, d: dict, default_length=None, gravity=None, unbalance_scale=1.0):
        self.t = _templates()
        self.g = float(d.get("environment", {}).get("gravity", 0.0) if gravity is None else gravity)
        tub, drum = d["tub"], d["drum"]
        J1 = np.asarray(tub["inertia"], float)
        J1 = np.diag(J1) if J1.ndim == 1 else J1
        self.m1 = float(tub["mass"])
        self.J1 = J1
        xd, zd = drum.get("axis", [0.0, 0.0])
        yd = float(drum.get("center", 0.0))
        self.dpt = np.array([xd, yd, zd], float)
        m2 = float(drum["mass"])
        self.m2 = m2
        self.Ja, self.Jp = float(drum["inertia"]["transverse"]), float(drum["inertia"]["polar"])
        unb = d.get("unbalance", [])
        self.points = []  # (μ, c (3,), e, φ)
        if len(unb) == 1 and "mass" not in unb[0] and abs(unb[0].get("axial", yd) - yd) == 0.0:
            U = float(unb[0]["amount"])
            self.points.append((m2, self.dpt.copy(), unbalance_scale * U / m2 if m2 > 0 else 0.0,
                                math.radians(unb[0].get("phase_deg", 0.0))))
            rest = 0.0
        else:
            rest = m2
            for u in unb:
                if "mass" not in u:
                    raise ValueError("unbalance without mass")
                mu = float(u["mass"])
                U = float(u["amount"]) if "amount" in u else mu * float(u["radius"])
                c = np.array([xd, u.get("axial", yd), zd], float)
                self.points.append((mu, c, unbalance_scale * U / mu, math.radians(u.get("phase_deg", 0.0))))
                rest -= mu
        self.m_rest = rest
        self.springs, self.shears, self.comps, self.dashpots, self.latdamps, self.compdamps = [], [], [], [], [], []
        for e in d.get("spring", []):
            a = np.asarray(e["attach"], float)
            if "components" in e:
                self.comps.append((a, np.asarray(e["components"], float)))
                continue
            n0 = _direction(e)
            b = world_end(e, default_length)
            self.springs.append((a, b, float(e["stiffness"]), float(e.get("preload", 0.0)), float(np.linalg.norm(b - a))))
            if e.get("lateral_stiffness", 0.0) > 0:
                self.shears.append((a, n0, float(e["lateral_stiffness"])))
        for e in d.get("damper", []):
            a = np.asarray(e["attach"], float)
            if "components" in e:
                self.compdamps.append((a, np.asarray(e["components"], float)))
                continue
            n0 = _direction(e)
            b = world_end(e, default_length)
            if e.get("damping", 0.0) > 0:
                self.dashpots.append((a, b, float(e["damping"])))
            if e.get("lateral_damping", 0.0) > 0:
                self.latdamps.append((a, n0, float(e["lateral_damping"])))

    # bodies: (template, extra parameters)
    def _bodies(self):
        J = self.J1
        yield "point", (self.m1, 0.0, 0.0, 0.0, 0.0, 0.0)
        yield "rot", (J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2], 0.0)
        if self.m_rest != 0.0:
            yield "point", (self.m_rest, *self.dpt, 0.0, 0.0)
        yield "rot", (self.Ja, 0.0, 0.0, self.Jp, 0.0, self.Ja, 1.0)
        for mu, c, e, ph in self.points:
            yield "point", (mu, *c, e, ph)

    def inertial(self, q, qd, th, w, wd):
        """(M (6,6), h (6,), τ row (6,), τ rest): Σ of the body templates (gravity in h)."""
        M = np.zeros((6, 6))
        h = np.zeros(6)
        tr = np.zeros(6)
        tz = 0.0
        st = (*q, *qd, th, w, wd, self.g)
        for name, par in self._bodies():
            Mc, hc, trc, tzc = self.t[name](*st, *par)
            M += np.asarray(Mc, float)
            h += np.asarray(hc, float).ravel()
            tr += np.asarray(trc, float).ravel()
            tz += float(tzc)
        return M, h, tr, tz

    def element_forces(self, q, qd):
        """Generalized forces of every element (6,): −∂V/∂q − ∂F/∂q̇."""
        Q = np.zeros(6)
        geo = (*q, *qd)
        for a, b, k, f0, l0 in self.springs:
            Q += np.asarray(self.t["spring"](*geo, *a, *b, k, f0, l0)[0], float).ravel()
        for a, n0, k in self.shears:
            Q += np.asarray(self.t["shear"](*geo, *a, *n0, k)[0], float).ravel()
        for a, kk in self.comps:
            Q += np.asarray(self.t["comp"](*geo, *a, *kk)[0], float).ravel()
        for a, b, h in self.dashpots:
            Q += np.asarray(self.t["dashpot"](*geo, *a, *b, h)[0], float).ravel()
        for a, n0, h in self.latdamps:
            Q += np.asarray(self.t["latdamp"](*geo, *a, *n0, h)[0], float).ravel()
        for a, hh in self.compdamps:
            Q += np.asarray(self.t["compdamp"](*geo, *a, *hh)[0], float).ravel()
        return Q

    def residual(self, q, qd, qdd, th, w, wd):
        """M·q̈ + h − Q_elements: zero on a solution."""
        M, h, _, _ = self.inertial(q, qd, th, w, wd)
        return M @ qdd + h - self.element_forces(q, qd)

    def acceleration(self, q, qd, th, w, wd):
        M, h, _, _ = self.inertial(q, qd, th, w, wd)
        return np.linalg.solve(M, self.element_forces(q, qd) - h)

    def drive_torque(self, q, qd, th, w, wd, qdd=None):
        """τ applied by the drive to the drum (its reaction on the tub), N·m."""
        M, h, tr, tz = self.inertial(q, qd, th, w, wd)
        if qdd is None:
            qdd = np.linalg.solve(M, self.element_forces(q, qd) - h)
        return float(tr @ qdd + tz)

    def energy(self, q, qd, th, w, spin=True):
        """(T, V): kinetic energy (spin=False: with the drum's relative spin ω set to 0) and the
        potential of gravity and the elements."""
        T = V = 0.0
        st = (*q, *qd, th, w if spin else 0.0, 0.0, self.g)
        for name, par in self._bodies():
            Tc, Vc = self.t[name + "_TV"](*st, *par)
            T += float(Tc)
            V += float(Vc)
        geo = (*q, *qd)
        for a, b, k, f0, l0 in self.springs:
            V += float(self.t["spring"](*geo, *a, *b, k, f0, l0)[1])
        for a, n0, k in self.shears:
            V += float(self.t["shear"](*geo, *a, *n0, k)[1])
        for a, kk in self.comps:
            V += float(self.t["comp"](*geo, *a, *kk)[1])
        return T, V

    def dissipation(self, q, qd):
        """Power dissipated by the dashpots (2 × Rayleigh function), W."""
        geo = (*q, *qd)
        P = 0.0
        for a, b, h in self.dashpots:
            P += float(self.t["dashpot"](*geo, *a, *b, h)[1])
        for a, n0, h in self.latdamps:
            P += float(self.t["latdamp"](*geo, *a, *n0, h)[1])
        for a, hh in self.compdamps:
            P += float(self.t["compdamp"](*geo, *a, *hh)[1])
        return P

    def tensions(self, q):
        return np.array([f0 + k * (float(self.t["spring"](*q, *np.zeros(6), *a, *b, k, f0, l0)[2]) - l0)
                         for a, b, k, f0, l0 in self.springs])

    def point(self, q, a):
        return np.array(self.t["point_pos"](*q, *a), float)

    def point_jacobian(self, q, a):
        return np.array(self.t["point_jac"](*q, *a), float)

    def static(self, q0=None, iterations=40):
        """The equilibrium of this model at rest (drum at rest, θ = 0), by Newton with a
        central-difference Jacobian from the drawn configuration; use with unbalance_scale=0 for
        the theory manual's q_s. -> (q_s, max |generalized force| there)."""
        z = np.zeros(6)
        q = np.zeros(6) if q0 is None else np.array(q0, float)
        F = lambda qq: self.element_forces(qq, z) - self.inertial(qq, z, 0.0, 0.0, 0.0)[1]
        for _ in range(iterations):
            f = F(q)
            K = np.zeros((6, 6))
            for j in range(6):
                dj = np.zeros(6)
                dj[j] = 1e-7
                K[:, j] = (F(q + dj) - F(q - dj)) / 2e-7
            step = np.linalg.solve(K, -f)
            lim = 0.02 / max(np.abs(step).max(), 0.02)  # globalised: at most 2 cm / 0.02 rad a step
            q = q + lim * step
            if np.abs(step).max() < 1e-14:
                break
        return q, float(np.abs(F(q)).max())

    def jacobians(self, q, w, wd, th=0.0, h=1e-6):
        """Central differences of F(q, q̇) = Q_elements − h at q̇ = 0: (M, −∂F/∂q̇, −∂F/∂q)."""
        z = np.zeros(6)
        M = self.inertial(q, z, th, w, wd)[0]

        def F(qq, qdd):
            return self.element_forces(qq, qdd) - self.inertial(qq, qdd, th, w, wd)[1]

        C = np.zeros((6, 6))
        K = np.zeros((6, 6))
        for j in range(6):
            dj = np.zeros(6)
            dj[j] = h
            C[:, j] = -(F(q, dj) - F(q, -dj)) / (2 * h)
            K[:, j] = -(F(q + dj, z) - F(q - dj, z)) / (2 * h)
        return M, C, K


# --------------------------------------------------------------------------- machines for the tests
def _rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def reference_large(ref_dict: dict, gravity=9.81, spring_length=0.22, damper_length=0.30, preload=None,
                    large=True) -> dict:
    """The reference machine with lengths (large=False: the scenario as today's schema has it)."""
    import copy

    d = copy.deepcopy(ref_dict)
    if not large:
        for e in d.get("spring", []) + d.get("damper", []):
            e.pop("length", None)
            e.pop("preload", None)
        d.pop("environment", None)
        return d
    d["environment"] = {"gravity": gravity}
    for e in d["spring"]:
        if "components" not in e:
            e["length"] = spring_length
            if preload is not None:
                e["preload"] = preload
    for e in d["damper"]:
        if "components" not in e:
            e["length"] = damper_length
    return d


def asymmetric(large=True, gravity=9.81) -> dict:
    """A machine tubdrum was not written around: offset drum axis (x_D, z_D ≠ 0, y_D ≠ 0), a full tub
    inertia tensor, two unbalances given by mass + radius in different planes, anchor and angle-form
    elements with rotation out of the XZ plane, preload, lateral stiffness and damping, bellows."""
    Rj = _rotation([0.3, 1.0, -0.4], 0.35)
    J = Rj @ np.diag([1.45, 2.05, 1.70]) @ Rj.T
    J = 0.5 * (J + J.T)
    d = {
        "name": "asymmetric test machine",
        "tub": {"mass": 45.0, "inertia": J.tolist()},
        "drum": {"mass": 14.0, "inertia": {"transverse": 0.30, "polar": 0.45}, "axis": [0.02, -0.03],
                 "center": 0.04},
        "unbalance": [{"mass": 0.8, "radius": 0.18, "axial": 0.12, "phase_deg": 30.0},
                      {"mass": 0.5, "radius": 0.20, "axial": -0.05, "phase_deg": 200.0}],
        "spring": [
            {"name": "left", "attach": [-0.21, -0.03, 0.23], "stiffness": 5500.0, "lateral_stiffness": 300.0,
             "angle_deg": 72.0, "splay": -1.0, "rotation_deg": 4.0},
            {"name": "right", "attach": [0.19, 0.02, 0.21], "stiffness": 6500.0, "lateral_stiffness": 150.0,
             "anchor": [0.26, 0.05, 0.52]},
            {"name": "bellows", "attach": [0.0, 0.20, 0.05], "components": [400.0, 3000.0, 1500.0]},
        ],
        "damper": [
            {"name": "left", "attach": [-0.15, -0.06, -0.25], "damping": 160.0, "lateral_damping": 20.0,
             "angle_deg": 68.0, "splay": 1.0, "rotation_deg": -3.0},
            {"name": "right", "attach": [0.16, -0.04, -0.24], "damping": 190.0, "anchor": [0.08, -0.02, -0.50]},
            {"name": "bellows", "attach": [0.0, 0.20, 0.05], "components": [36.0, 150.0, 100.0]},
        ],
        "probe": [{"name": "front edge top", "point": [0.0, 0.175, 0.30]}],
    }
    if large:
        d["environment"] = {"gravity": gravity}
        d["spring"][0].update(length=0.30, preload=150.0)
        d["spring"][1].update(preload=200.0)
        d["damper"][0].update(length=0.25)
    return d
