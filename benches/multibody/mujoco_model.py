"""The reference machine as a MuJoCo multibody model, and a run-up on it.

- the tub: a free body (``freejoint``) with m₁ and J₁ about its centre of mass at the origin;
- the drum: a child body on a hinge about the tub's +Y at (x_D, y_D, z_D) (hinge angle = θ: a
  positive rotation about +Y takes +X toward −Z, as in MODEL.md). Its mass m₂ carries the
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
and (ii) the drum's rotating centre of mass (inertia terms of order m₂·e that MODEL.md drops, as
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
        forcing (MODEL.md, Q from θ(t)) on the tub at every Runge–Kutta stage, rotated with the tub."""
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
