"""The reference machine as an Exudyn multibody model, and a run-up on it (the MuJoCo model's twin).

- the tub: a free rigid body (``ObjectRigidBody`` on an Euler-parameter node) with m₁ and J₁ about
  its centre of mass at the origin;
- the drum: a second free rigid body whose reference point is the spin axis' point (x_D, y_D, z_D).
  Its mass m₂ carries the unbalance physically, as in the MuJoCo model: the centre of mass sits at
  Σ Uₖρₖ/m₂ off the axis (``RigidBodyInertia(com=...)``) and the couple part is a product of
  inertia about the reference point, while J_p / J_a are the balanced drum's moments;
- the drive: a generic joint (``ObjectJointGeneric``, all six relative axes locked) between tub and
  drum at the axis point whose ``offsetUserFunction`` returns the relative rotation θ(t) about the
  tub's +Y (a Tait–Bryan offset added to the tub-side joint frame). That is a revolute joint with a
  kinematically prescribed angle — exact, unlike MuJoCo's stiff PD servo. Exudyn evaluates this
  offset only in index-3 generalized-α integration, so the implicit solver is the one used here;
  its explicit solvers (RK44, DOPRI5, …) only eliminate coordinate constraints to ground and would
  silently drop this joint (``explicitIntegration.eliminateConstraints``);
- every spring and damper element becomes one to three 1-D spring-dampers
  (``ObjectConnectorSpringDamper`` via ``CreateSpringDamper``; split by ``elements.py``) from a point
  on the tub to a ground point ``spring_length`` away along the element's direction, reference length
  = that length (no preload);
- gravity off; the probe's displacement is a ``SensorBody`` (``Displacement`` at the probe point),
  stored in memory every ``sample_dt``.

Like MuJoCo, Exudyn integrates the nonlinear multibody model, so against the linear model of
docs/theory.md it differs by spring geometry (≈ amplitude / spring length), by the drive reaction turning
the tub (β ≈ J_p·ω̇/a₅₅), and by the rotating centre of mass / follower unbalance force; the
diagnostics in compare.py separate them.
"""

from __future__ import annotations

import numpy as np

from .elements import drum_mass_properties, machine_elements



class RunUp:
    """A linear ramp from rest to ``speed_end`` in ``duration``, fixed step ``timestep``."""

    def __init__(self, machine_dict: dict, speed_end: float, duration: float, timestep: float,
                 spring_length: float = 0.5, unbalance_scale: float = 1.0, spectral_radius: float = 0.9,
                 node_type: str = "RotationEulerParameters"):
        import exudyn  # noqa: F401  (fails early if missing)

        self.d = machine_dict
        self.accel = speed_end / duration
        self.duration = duration
        self.timestep = timestep
        self.spring_length = spring_length
        self.unbalance_scale = unbalance_scale
        self.spectral_radius = spectral_radius
        self.node_type = node_type

    def _build(self, sample_dt: float, probe: int):
        import exudyn as exu
        import exudyn.utilities  # noqa: F401  (adds the Create* extensions to MainSystem)
        from exudyn.utilities import ObjectGround, RigidBodyInertia, SensorBody

        d = self.d
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        ground = mbs.AddObject(ObjectGround())
        nt = getattr(exu.NodeType, self.node_type)
        tub = d["tub"]
        J1 = np.asarray(tub["inertia"], float)
        J1 = np.diag(J1) if J1.ndim == 1 else J1
        b_tub = mbs.CreateRigidBody(inertia=RigidBodyInertia(float(tub["mass"]), J1),
                                    referencePosition=[0.0, 0.0, 0.0], gravity=[0.0, 0.0, 0.0], nodeType=nt)
        xd, zd = d["drum"].get("axis", [0.0, 0.0])
        pd = np.array([xd, d["drum"].get("center", 0.0), zd], float)
        m2, c, I0 = drum_mass_properties(d, self.unbalance_scale)
        b_drum = mbs.CreateRigidBody(inertia=RigidBodyInertia(m2, I0, c), referencePosition=pd,
                                     gravity=[0.0, 0.0, 0.0], nodeType=nt)
        acc, t_ramp = self.accel, self.duration

        def theta(mbs, t, item, par):  # relative rotation about the tub's +Y (Tait–Bryan offset, index 4)
            tt = min(t, t_ramp)
            return [0.0, 0.0, 0.0, 0.0, 0.5 * acc * tt * tt + (acc * t_ramp * (t - t_ramp) if t > t_ramp else 0.0),
                    0.0]

        def theta_t(mbs, t, item, par):
            return [0.0, 0.0, 0.0, 0.0, acc * min(t, t_ramp), 0.0]

        self.joint = mbs.CreateGenericJoint(itemNumbers=[b_tub, b_drum], position=pd, constrainedAxes=[1] * 6,
                                            useGlobalFrame=True, offsetUserFunction=theta,
                                            offsetUserFunction_t=theta_t, show=False)
        L = self.spring_length
        for kind, _, r, coef, n in machine_elements(d):
            k, dmp = (coef, 0.0) if kind == "spring" else (0.0, coef)
            mbs.CreateSpringDamper(itemNumbers=[b_tub, ground], localPosition0=r, localPosition1=r + L * n,
                                   referenceLength=L, stiffness=k, damping=dmp, show=False)
        p = np.asarray(d["probe"][probe]["point"], float)
        sens = mbs.AddSensor(SensorBody(bodyNumber=b_tub, localPosition=p, storeInternal=True, writeToFile=False,
                                        outputVariableType=exu.OutputVariableType.Displacement))
        mbs.Assemble()
        s = exu.SimulationSettings()
        ti = s.timeIntegration
        ti.endTime = self.duration
        ti.numberOfSteps = int(round(self.duration / self.timestep))
        ti.generalizedAlpha.spectralRadius = self.spectral_radius
        ti.verboseMode = 0
        s.solutionSettings.writeSolutionToFile = False
        s.solutionSettings.sensorsWritePeriod = sample_dt
        s.displayComputationTime = False
        s.displayStatistics = False
        return exu, mbs, s, sens, b_drum

    def run(self, sample_dt: float = 1e-3, probe: int = 0):
        """-> (t (k,), u (k, 3): the probe's displacement, exact (R·r − r + translation), Newton
        iterations of the whole run). The model is built inside the timed run, as a user would."""
        exu, mbs, s, sens, _ = self._build(sample_dt, probe)
        ok = mbs.SolveDynamic(s, solverType=exu.DynamicSolverType.GeneralizedAlpha)
        if ok is False:
            raise RuntimeError("Exudyn SolveDynamic did not converge")
        data = np.asarray(mbs.GetSensorStoredData(sens))
        return data[:, 0], data[:, 1:4]

    def probe_at(self, t_eval, sample_dt: float = 1e-3, probe: int = 0):
        t, u = self.run(sample_dt, probe)
        return np.column_stack([np.interp(t_eval, t, u[:, i]) for i in range(3)])


# ============================================================================ large-motion model
# The MuJoCo large-motion model's twin (mujoco_model.py, "large-motion model"; RunUp above is left as
# it was): gravity on both bodies; each element a spring-damper between the tub point a and the theory manual's
# world point b with reference length ℓ₀ − f₀/k (so the drawn tension is the preload f₀); bellows and
# lateral elements as long (elements.LONG) spring-dampers along fixed world directions; the theory manual's
# drum (rest + unbalance point masses, ``elements.drum_bodies``) as one body on the prescribed generic
# joint, which is exact (no servo). Both bodies keep the drawn configuration as their reference and
# start displaced to the static pose (the joint's frames come from the reference configuration, where
# tub and drum have the same relative pose as at the start). The static pose: ``elements.static_pose``
# (Newton on the same 1-D springs and masses, NumPy) unless ``pose0`` is given.
class LargeMotionRun:
    def __init__(self, machine_dict: dict, table, t_end: float, timestep: float, spectral_radius: float = 0.9,
                 unbalance_scale: float = 1.0, pose0=None, long_length: float | None = None):
        import exudyn  # noqa: F401  (fails early if missing)

        from .elements import Profile

        self.d = machine_dict
        self.table = table
        self.profile = Profile(table)
        self.t_end = float(t_end)
        self.timestep = float(timestep)
        self.spectral_radius = spectral_radius
        self.unbalance_scale = unbalance_scale
        self.long_length = long_length
        if pose0 is None:
            from .elements import static_pose

            pose0, _ = static_pose(machine_dict, long_length)
        self.pose0 = np.asarray(pose0, float)

    def _build(self, sample_dt: float, probe: int, omega0=None):
        """``omega0``: the drum's initial angular velocity handed to CreateRigidBody (global axes)."""
        import exudyn as exu
        import exudyn.utilities  # noqa: F401
        from exudyn.utilities import ObjectGround, RigidBodyInertia, SensorBody

        from .elements import LONG, drum_bodies, large_motion_elements, rotation

        d = self.d
        g = float(d.get("environment", {}).get("gravity", 0.0))
        grav = [0.0, 0.0, -g]
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        ground = mbs.AddObject(ObjectGround())
        nt = exu.NodeType.RotationEulerParameters
        tub = d["tub"]
        J1 = np.asarray(tub["inertia"], float)
        J1 = np.diag(J1) if J1.ndim == 1 else J1
        q0 = self.pose0
        R0 = rotation(q0)
        r0 = q0[:3]
        b_tub = mbs.CreateRigidBody(inertia=RigidBodyInertia(float(tub["mass"]), J1), referencePosition=[0.0, 0.0, 0.0],
                                    initialDisplacement=list(r0), initialRotationMatrix=R0, gravity=grav, nodeType=nt)
        xd, zd = d["drum"].get("axis", [0.0, 0.0])
        pd = np.array([xd, d["drum"].get("center", 0.0), zd], float)
        m2, c, Ic = drum_bodies(d, self.unbalance_scale)
        # RigidBodyInertia(mass, inertia about the COM, com): Exudyn's body reference point is the axis point
        w0 = self.profile(0.0)[1]
        b_drum = mbs.CreateRigidBody(inertia=RigidBodyInertia(m2, Ic, c, inertiaTensorAtCOM=True), referencePosition=pd,
                                     initialDisplacement=list(r0 + R0 @ pd - pd), initialRotationMatrix=R0,
                                     initialAngularVelocity=list(R0 @ np.array([0.0, w0, 0.0]) if omega0 is None else omega0),
                                     gravity=grav, nodeType=nt)
        self._drum = b_drum
        prof = self.profile

        def theta(mbs, t, item, par):
            return [0.0, 0.0, 0.0, 0.0, prof(t)[0], 0.0]

        def theta_t(mbs, t, item, par):
            return [0.0, 0.0, 0.0, 0.0, prof(t)[1], 0.0]

        mbs.CreateGenericJoint(itemNumbers=[b_tub, b_drum], position=pd, constrainedAxes=[1] * 6, useGlobalFrame=True,
                               offsetUserFunction=theta, offsetUserFunction_t=theta_t, show=False)
        for kind, _, a, b, coef, rest in large_motion_elements(d, self.long_length or LONG):
            k, h = (coef, 0.0) if kind == "spring" else (0.0, coef)
            ref_len = rest if kind == "spring" else float(np.linalg.norm(b - a))
            mbs.CreateSpringDamper(itemNumbers=[b_tub, ground], localPosition0=a, localPosition1=b,
                                   referenceLength=ref_len, stiffness=k, damping=h, show=False)
        p = np.asarray(d["probe"][probe]["point"], float)
        sens = mbs.AddSensor(SensorBody(bodyNumber=b_tub, localPosition=p, storeInternal=True, writeToFile=False,
                                        outputVariableType=exu.OutputVariableType.Position))
        mbs.Assemble()
        s = exu.SimulationSettings()
        ti = s.timeIntegration
        ti.endTime = self.t_end
        ti.numberOfSteps = int(round(self.t_end / self.timestep))
        ti.generalizedAlpha.spectralRadius = self.spectral_radius
        ti.verboseMode = 0
        s.solutionSettings.writeSolutionToFile = False
        s.solutionSettings.sensorsWritePeriod = sample_dt
        s.displayComputationTime = False
        s.displayStatistics = False
        return exu, mbs, s, sens

    def run(self, sample_dt: float = 1e-3, probe: int = 0):
        """-> (t (k,), u (k, 3): the probe's displacement from its static position)."""
        from .elements import rotation

        # CreateRigidBody's initialAngularVelocity does not come out as given on a rotated Euler-parameter
        # node (Exudyn 1.13.6: R0·e_y·ω requested at a 1.15° tilt, 1.5× its z component delivered, so the
        # start violated the joint's velocity level and the tub took an impulse of millimetres).
        # The map is linear: correct the request until the body's initial angular velocity is R0·e_y·ω(0).
        target = rotation(self.pose0) @ np.array([0.0, self.profile(0.0)[1], 0.0])
        om = target.copy()
        for _ in range(8):
            exu, mbs, s, sens = self._build(sample_dt, probe, om)
            got = np.asarray(mbs.GetObjectOutputBody(self._drum, exu.OutputVariableType.AngularVelocity, localPosition=[0.0] * 3,
                                                     configuration=exu.ConfigurationType.Initial), float)
            err = target - got
            if np.abs(err).max() <= 1e-13 * max(np.abs(target).max(), 1.0):
                break
            om = om + err
        self.initial_omega_error = float(np.abs(err).max())
        ok = mbs.SolveDynamic(s, solverType=exu.DynamicSolverType.GeneralizedAlpha)
        if ok is False:
            raise RuntimeError("Exudyn SolveDynamic did not converge")
        data = np.asarray(mbs.GetSensorStoredData(sens))
        return data[:, 0], data[:, 1:4] - data[0, 1:4]
