"""The reference machine as a MuJoCo multibody model, and a run-up on it.

- the tub: a free body (``freejoint``) with m₁ and J₁ about its centre of mass at the origin;
- the drum: a child body on a hinge about the tub's +Y at (x_D, y_D, z_D) (hinge angle = θ: a
  positive rotation about +Y takes +X toward −Z, as in docs/theory.md). Its mass m₂ carries the
  unbalance physically: the centre of mass sits at Σ Uₖρₖ/m₂ off the axis and the couple part is
  a product of inertia, while its inertia about the spin axis is J_p and about the transverse axes
  J_a (parallel-axis terms subtracted), so it is the linear model's drum plus its unbalance;
- every spring and damper element becomes one to three spatial tendons (see elements.py) from a
  site on the tub to a world site ``tendon_length`` away along the element's direction, with zero
  preload (rest length = the initial length);
- the drive: the hinge follows θ(t), ω(t) through a stiff PD servo (position + velocity actuators)
  plus a feed-forward torque J_p·ω̇; the targets are set in ``mjcb_control`` from ``d.time``, which
  MuJoCo calls at every Runge–Kutta stage, so the drive is not zero-order-held;
- gravity off, no contacts (no geoms).

MuJoCo integrates the full nonlinear rigid-body dynamics, so against the linear model it differs
by (i) tendon geometry (a tendon turns as the tub moves: relative size ≈ amplitude / tendon length)
and (ii) the drum's rotating centre of mass (inertia terms of order m₂·e that docs/theory.md drops, as
the paper does), besides its own integration error. ``unbalance_scale`` shrinks the unbalance
(and so both nonlinear effects) to show that.
"""

from __future__ import annotations

import numpy as np

from .elements import drum_mass_properties, machine_elements


def _fmt(v):
    return " ".join(f"{x:.17g}" for x in np.ravel(v))


def build_xml(d: dict, timestep: float, integrator: str = "RK4", tendon_length: float = 0.5,
              unbalance_scale: float = 1.0, kp: float = 4e5, kv: float = 500.0, unbalance_mass: bool = True) -> str:
    tub = d["tub"]
    J1 = np.asarray(tub["inertia"], float)
    J1 = np.diag(J1) if J1.ndim == 1 else J1
    drum = d["drum"]
    xd, zd = drum.get("axis", [0.0, 0.0])
    yd = drum.get("center", 0.0)
    # the unbalance as the drum's own mass distribution (drum frame = tub frame at θ = 0)
    m2, c, I0 = drum_mass_properties(d, unbalance_scale if unbalance_mass else 0.0)
    Ic = I0 - m2 * (c @ c * np.eye(3) - np.outer(c, c))
    full = lambda I: _fmt([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])

    tub_sites, world_sites, tendons = [], [], []
    for i, (kind, name, r, coef, n) in enumerate(machine_elements(d)):
        tub_sites.append(f'<site name="a{i}" pos="{_fmt(r)}"/>')
        world_sites.append(f'<site name="b{i}" pos="{_fmt(r + tendon_length * n)}"/>')
        attr = f'stiffness="{coef:.17g}" springlength="{tendon_length:.17g}"' if kind == "spring" \
            else f'damping="{coef:.17g}"'
        tendons.append(f'<spatial name="t{i}" {attr}><site site="a{i}"/><site site="b{i}"/></spatial>')
    probes = [f'<site name="probe{i}" pos="{_fmt(p["point"])}"/>' for i, p in enumerate(d.get("probe", []))]
    return f"""<mujoco model="tubdrum reference">
  <option timestep="{timestep:.17g}" integrator="{integrator}" gravity="0 0 0">
    <flag contact="disable"/>
  </option>
  <worldbody>
    {' '.join(world_sites)}
    <body name="tub" pos="0 0 0">
      <freejoint name="tub"/>
      <inertial pos="0 0 0" mass="{tub['mass']:.17g}" fullinertia="{full(J1)}"/>
      {' '.join(tub_sites)} {' '.join(probes)}
      <body name="drum" pos="{_fmt([xd, yd, zd])}">
        <joint name="spin" type="hinge" axis="0 1 0"/>
        <inertial pos="{_fmt(c)}" mass="{m2:.17g}" fullinertia="{full(Ic)}"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    {' '.join(tendons)}
  </tendon>
  <actuator>
    <position name="servo_p" joint="spin" kp="{kp:.17g}"/>
    <velocity name="servo_v" joint="spin" kv="{kv:.17g}"/>
    <motor name="feedforward" joint="spin" gear="1"/>
  </actuator>
</mujoco>"""


def cardan(pose: np.ndarray) -> np.ndarray:
    """(k, 7) [x, y, z, qw, qx, qy, qz] -> (k, 6) [x, y, z, α, β, γ] with R = Rx(α)·Ry(β)·Rz(γ)."""
    w, x, y, z = pose[:, 3], pose[:, 4], pose[:, 5], pose[:, 6]
    r02 = 2 * (x * z + w * y)
    r12 = 2 * (y * z - w * x)
    r22 = 1 - 2 * (x * x + y * y)
    r01 = 2 * (x * y - w * z)
    r00 = 1 - 2 * (y * y + z * z)
    beta = np.arcsin(np.clip(r02, -1, 1))
    alpha = np.arctan2(-r12, r22)
    gamma = np.arctan2(-r01, r00)
    return np.column_stack([pose[:, :3], alpha, beta, gamma])


class RunUp:
    """A linear ramp from rest to ``speed_end`` in ``duration``; ``run`` returns the probe's
    displacement (k, 3) at ``t_samples`` (multiples of ``sample_every`` steps)."""

    def __init__(self, machine_dict: dict, speed_end: float, duration: float, timestep: float,
                 integrator: str = "RK4", tendon_length: float = 0.5, unbalance_scale: float = 1.0,
                 unbalance_mass: bool = True):
        """``unbalance_mass=False``: a balanced drum, and the unbalance applied as the linear model's
        forcing (docs/theory.md, Q from θ(t)) on the tub at every Runge–Kutta stage, rotated with the tub."""
        import mujoco
        import sys, os

        sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        from alt_impl import Model  # noqa: E402  (forcing data only)

        self.unbalance_mass = unbalance_mass
        self.forcing = None
        if not unbalance_mass:
            import tubdrum

            mdl = Model(tubdrum.Machine.from_dict(machine_dict))
            self.forcing = (unbalance_scale * mdl.U, mdl.phase, mdl.points)

        self.mujoco = mujoco
        self.accel = speed_end / duration
        self.duration = duration
        self.jp = machine_dict["drum"]["inertia"]["polar"]
        self.xml = build_xml(machine_dict, timestep, integrator, tendon_length, unbalance_scale,
                             unbalance_mass=unbalance_mass)
        self.timestep = timestep

    def run(self, sample_dt: float, probe: int = 0):
        """-> (q (k, 6): the tub's translation and Cardan angles R = Rx(α)·Ry(β)·Rz(γ) from its
        quaternion; u (k, 3): the probe's exact displacement R·r − r + translation; the drive's
        final angle error, rad)."""
        mj = self.mujoco
        model = mj.MjModel.from_xml_string(self.xml)  # built inside the timed run, as a user would
        data = mj.MjData(model)
        acc, jp, t_ramp = self.accel, self.jp, self.duration
        forcing = self.forcing
        tub = mj.mj_name2id(model, mj.mjtObj.mjOBJ_BODY, "tub")

        def control(m, d):
            t = min(d.time, t_ramp)
            wd = acc if d.time < t_ramp else 0.0
            d.ctrl[0] = 0.5 * acc * t * t
            d.ctrl[1] = acc * t
            d.ctrl[2] = jp * wd
            if forcing is not None:
                U, ph, P = forcing
                th, w = 0.5 * acc * t * t + ph, acc * t
                c, s = np.cos(th), np.sin(th)
                f = np.stack([U * (w * w * c + wd * s), np.zeros_like(U), U * (-w * w * s + wd * c)], axis=1)
                R = d.xmat[tub].reshape(3, 3)
                d.xfrc_applied[tub, :3] = R @ f.sum(0)
                d.xfrc_applied[tub, 3:] = R @ np.cross(P, f).sum(0)

        mj.set_mjcb_control(control)
        try:
            every = int(round(sample_dt / self.timestep))
            n = int(round(self.duration / sample_dt))
            sid = mj.mj_name2id(model, mj.mjtObj.mjOBJ_SITE, f"probe{probe}")
            mj.mj_forward(model, data)
            p0 = data.site_xpos[sid].copy()
            out = np.zeros((n + 1, 3))
            pose = np.zeros((n + 1, 7))
            pose[0, 3] = 1.0
            step = mj.mj_step
            for i in range(1, n + 1):
                step(model, data, every)
                out[i] = data.site_xpos[sid] - p0
                pose[i] = data.qpos[:7]
            spin = data.qpos[model.jnt_qposadr[1]]
            return cardan(pose), out, float(spin - 0.5 * acc * t_ramp**2)
        finally:
            mj.set_mjcb_control(None)


# ============================================================================ large-motion model
# docs/theory.md, "Gravity and large motion", in MuJoCo (the functions above, the
# linear benchmark's model with fixed 0.5 m tendons and no gravity, are left as they were):
#
# - gravity along −Z of the world (``[environment] gravity``);
# - each axial spring a spatial tendon from the tub site a to the world site b of docs/theory.md (the anchor,
#   or a ± ℓ₀·n on the side away from O) with ``springlength`` = ℓ₀ − f₀/k, the unstretched length,
#   so that its tension in the drawn configuration is the preload f₀ and f = f₀ + k(ℓ − ℓ₀) after;
#   each axial dashpot a tendon a → b with ``damping`` h (force h·ℓ̇ along the tendon);
# - ``components`` elements (the door bellows: a potential ½Σkᵢuᵢ² in world axes) and lateral
#   stiffness / damping (½k_lat|(I − n₀n₀ᵀ)u|²) have no tendon form: each becomes long tendons
#   (``elements.LONG`` = 10 km) along the fixed world directions (X, Y, Z; the two normals of n₀), a
#   shear spring in the limit L → ∞; the error is ≈ |u|/L of the element's force (elements.py:
#   5e-6 of the bellows' force at the reference's 46 mm sag, < 1e-6 of the response);
# - the drum: the theory manual's rest of the drum (m₂ − Σμₖ, J_a, J_p) plus the unbalance point masses as
#   one rigid body on the hinge (``elements.drum_bodies``): its inertia about the axis is J_p + Σμₖeₖ²,
#   and the drive's feed-forward uses that;
# - the drive is still a PD servo (MuJoCo cannot prescribe a joint's motion in time), so the drum
#   lags θ(t) by the disturbance torque / kp. Against the sympy reference (tests/
#   large_motion_reference.py, DOP853 at rtol 1e-12) at 600 rpm for 1 s that compliance is the
#   largest error: 4.9e-5 of the peak at the linear bench's kp = 4e5 N·m/rad, 7.6e-6 (reference) and
#   3e-6 (tilted) at kp = 4e6, kv = 1600 N·m·s/rad (the default here; the servo's poles, 3200 rad/s
#   at ζ 0.63, are inside RK4's stability region up to dt ≈ 0.7 ms; kp = 1.6e7 diverges at 0.5 ms);
# - the start: the static equilibrium of this MuJoCo model (balanced drum at rest), found by Newton
#   iterations on MuJoCo's own qacc (``static_pose``), so that the comparison is not started off
#   equilibrium by a pose taken from elsewhere; ``static_pose`` also reports the residual of a given
#   pose (tubdrum's q_s), which is how the two equilibria are compared.
def build_large_xml(d: dict, timestep: float, integrator: str = "RK4", unbalance_scale: float = 1.0,
                    kp: float = 4e6, kv: float = 1600.0, long_length: float | None = None) -> str:
    from .elements import LONG, drum_bodies, large_motion_elements

    tub = d["tub"]
    J1 = np.asarray(tub["inertia"], float)
    J1 = np.diag(J1) if J1.ndim == 1 else J1
    drum = d["drum"]
    xd, zd = drum.get("axis", [0.0, 0.0])
    yd = drum.get("center", 0.0)
    m2, c, Ic = drum_bodies(d, unbalance_scale)
    full = lambda I: _fmt([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])
    g = float(d.get("environment", {}).get("gravity", 0.0))
    tub_sites, world_sites, tendons = [], [], []
    for i, (kind, name, a, b, coef, rest) in enumerate(large_motion_elements(d, long_length or LONG)):
        tub_sites.append(f'<site name="a{i}" pos="{_fmt(a)}"/>')
        world_sites.append(f'<site name="b{i}" pos="{_fmt(b)}"/>')
        attr = f'stiffness="{coef:.17g}" springlength="{rest:.17g}"' if kind == "spring" else f'damping="{coef:.17g}"'
        tendons.append(f'<spatial name="t{i}" {attr}><site site="a{i}"/><site site="b{i}"/></spatial>')
    probes = [f'<site name="probe{i}" pos="{_fmt(p["point"])}"/>' for i, p in enumerate(d.get("probe", []))]
    return f"""<mujoco model="tubdrum large motion">
  <option timestep="{timestep:.17g}" integrator="{integrator}" gravity="0 0 {-g:.17g}">
    <flag contact="disable"/>
  </option>
  <worldbody>
    {' '.join(world_sites)}
    <body name="tub" pos="0 0 0">
      <freejoint name="tub"/>
      <inertial pos="0 0 0" mass="{tub['mass']:.17g}" fullinertia="{full(J1)}"/>
      {' '.join(tub_sites)} {' '.join(probes)}
      <body name="drum" pos="{_fmt([xd, yd, zd])}">
        <joint name="spin" type="hinge" axis="0 1 0"/>
        <inertial pos="{_fmt(c)}" mass="{m2:.17g}" fullinertia="{full(Ic)}"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    {' '.join(tendons)}
  </tendon>
  <actuator>
    <position name="servo_p" joint="spin" kp="{kp:.17g}"/>
    <velocity name="servo_v" joint="spin" kv="{kv:.17g}"/>
    <motor name="feedforward" joint="spin" gear="1"/>
  </actuator>
</mujoco>"""


def static_pose(d: dict, pose=None, iterations: int = 30):
    """Newton on MuJoCo's qacc = 0 (balanced drum at rest, servo holding θ = 0) from the drawn
    configuration: -> (pose (6,) Cardan, residual max|qacc| at it, residual at ``pose`` if given)."""
    import mujoco as mj

    model = mj.MjModel.from_xml_string(build_large_xml(d, 1e-3, "RK4", unbalance_scale=0.0))
    data = mj.MjData(model)
    nv = model.nv

    def qacc(qpos):
        data.qpos[:] = qpos
        data.qvel[:] = 0.0
        data.ctrl[:] = 0.0
        mj.mj_forward(model, data)
        return data.qacc.copy()

    def residual_of(p6):
        from .elements import quaternion

        qp = np.zeros(model.nq)
        qp[:3] = p6[:3]
        qp[3:7] = quaternion(p6)
        return float(np.abs(qacc(qp)).max())

    qpos = np.zeros(model.nq)
    qpos[3] = 1.0
    h = 1e-7
    for _ in range(iterations):
        a0 = qacc(qpos)
        if np.abs(a0).max() < 1e-12:
            break
        Jm = np.zeros((nv, nv))
        for j in range(nv):
            dv = np.zeros(nv)
            dv[j] = h
            qp, qm = qpos.copy(), qpos.copy()
            mj.mj_integratePos(model, qp, dv, 1.0)
            mj.mj_integratePos(model, qm, -dv, 1.0)
            Jm[:, j] = (qacc(qp) - qacc(qm)) / (2 * h)
        step = np.linalg.solve(Jm, -a0)
        mj.mj_integratePos(model, qpos, step, 1.0)
    res = float(np.abs(qacc(qpos)).max())
    p6 = cardan(qpos[None, :7])[0]
    return p6, res, (residual_of(np.asarray(pose, float)) if pose is not None else None)


class LargeMotionRun:
    """A run of the large-motion model along a piecewise-linear speed table [(t, ω)], from rest at the
    static equilibrium (drum at θ = 0 with ω(0)), fixed step ``timestep``. ``run`` returns (t, pose
    (k, 6) Cardan from the drawn configuration, probe displacement from its static position (k, 3),
    drive angle error at the end, rad)."""

    def __init__(self, d: dict, table, t_end: float, timestep: float, integrator: str = "RK4",
                 unbalance_scale: float = 1.0, long_length: float | None = None):
        from .elements import Profile, drum_bodies

        self.d, self.t_end, self.timestep, self.integrator = d, float(t_end), float(timestep), integrator
        self.profile = Profile(table)
        m2, c, Ic = drum_bodies(d, unbalance_scale)
        self.j_axis = Ic[1, 1] + m2 * (c[0] ** 2 + c[2] ** 2)
        self.xml = build_large_xml(d, timestep, integrator, unbalance_scale, long_length=long_length)
        self.pose0 = None

    def run(self, sample_dt: float, probe: int = 0):
        import mujoco as mj

        from .elements import quaternion

        if self.pose0 is None:
            self.pose0, res, _ = static_pose(self.d)
            self.static_residual = res
        model = mj.MjModel.from_xml_string(self.xml)
        data = mj.MjData(model)
        prof, jax = self.profile, self.j_axis

        def control(m, dd):
            th, w, wd = prof(dd.time)
            dd.ctrl[0] = th
            dd.ctrl[1] = w
            dd.ctrl[2] = jax * wd

        data.qpos[:3] = self.pose0[:3]
        data.qpos[3:7] = quaternion(self.pose0)
        data.qpos[7] = 0.0
        data.qvel[:] = 0.0
        data.qvel[6] = prof(0.0)[1]
        mj.set_mjcb_control(control)
        try:
            every = int(round(sample_dt / self.timestep))
            n = int(round(self.t_end / sample_dt))
            sid = mj.mj_name2id(model, mj.mjtObj.mjOBJ_SITE, f"probe{probe}")
            mj.mj_forward(model, data)
            p0 = data.site_xpos[sid].copy()
            out = np.zeros((n + 1, 3))
            pose = np.zeros((n + 1, 7))
            pose[0] = data.qpos[:7]
            for i in range(1, n + 1):
                mj.mj_step(model, data, every)
                out[i] = data.site_xpos[sid] - p0
                pose[i] = data.qpos[:7]
            drive = float(data.qpos[7] - prof(data.time)[0])
            return np.arange(n + 1) * sample_dt, cardan(pose), out, drive
        finally:
            mj.set_mjcb_control(None)
