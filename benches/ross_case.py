"""A case tubdrum and ROSS both express exactly: a rigid rotor on two elastic, damped bearings.

tubdrum side: the drum is the rotor (mass, transverse and polar inertia of the reference drum), the
tub is made almost massless (it only has to be positive definite), and each bearing is a spring plus
a damper with ``components`` at an axial position y on the spin axis. The bearings are anisotropic
(k_x ≠ k_z) and not symmetric about the centre of mass, so translation, tilt and gyroscopics all
couple; one static unbalance sits off the centre of mass.

ROSS side (``ross-rotordynamics``): its rotor axis is its z, so ROSS (x, y, z) = our (x, −z, y),
ROSS α = our α, ROSS β = our −γ, ROSS θ (torsion) = our β. A shaft of five elements spans the case
symmetrically about the disk; its Young's modulus is raised ×1e5 so it is rigid, and its own
rigid-body mass, transverse inertia and polar inertia (measured by projecting ROSS's own M and G on
rigid-body motions) are subtracted from the disk, so that shaft + disk = our rigid rotor exactly.
Bearing stiffness k_xx = our k_x, k_yy = our k_z, k_zz = our k_y (axial); no torsional stiffness
(the torsion mode is rigid: ROSS filters it, tubdrum reports it as a rigid-body mode).
"""

from __future__ import annotations

import numpy as np

# the case (SI)
DISK = dict(mass=12.5, transverse=0.25, polar=0.40)  # the ROSS disk (the reference drum's values)
TUB = dict(mass=1e-3, inertia=1e-5)  # "massless-ish" tub at the disk node
BEARINGS = [  # our y, (kx, ky, kz) N/m, (cx, cy, cz) N s/m
    dict(y=-0.15, k=(2.0e4, 1.0e4, 3.0e4), c=(60.0, 40.0, 90.0)),
    dict(y=+0.25, k=(2.5e4, 1.0e4, 3.5e4), c=(70.0, 40.0, 80.0)),
]
UNBALANCE = dict(amount=0.01, axial=0.25, phase_deg=30.0)  # in the front bearing's plane
SHAFT = dict(odl=0.08, rho=785.0, E_scale=1e4)  # a tenth of steel's density, ×1e4 its stiffness


def _node_positions():
    """Our y of the ROSS nodes (bearings, disk at y = 0, unbalance plane), and ROSS z (= y − y_min)."""
    ys = sorted({0.0, UNBALANCE["axial"], *(b["y"] for b in BEARINGS)})
    return [y - ys[0] for y in ys], ys


def ross_rotor():
    """A fresh ROSS rotor (ROSS caches modal and frequency results per Rotor object)."""
    import ross as rs

    zs, ys = _node_positions()
    mat = rs.Material(name="rigid_light", rho=SHAFT["rho"], E=2.1e11 * SHAFT["E_scale"],
                      G_s=8.1e10 * SHAFT["E_scale"])
    shaft = [rs.ShaftElement(L=zs[i + 1] - zs[i], idl=0.0, odl=SHAFT["odl"], material=mat,
                             shear_effects=True, rotary_inertia=True, gyroscopic=True)
             for i in range(len(zs) - 1)]
    disks = [rs.DiskElement(n=ys.index(0.0), m=DISK["mass"], Id=DISK["transverse"], Ip=DISK["polar"])]
    brgs = []
    for b in BEARINGS:
        kx, ky, kz = b["k"]
        cx, cy, cz = b["c"]
        brgs.append(rs.BearingElement(n=ys.index(b["y"]), kxx=kx, kyy=kz, kzz=ky, cxx=cx, cyy=cz, czz=cy))
    return rs.Rotor(shaft, disks, brgs)


def rigid_properties(rotor):
    """ROSS rotor as one rigid body, from its own M and G projected on rigid motions about the disk
    node (our y = 0): mass, first moment along the axis, tilt inertia about the node, polar inertia."""
    zs, ys = _node_positions()
    z0 = zs[ys.index(0.0)]
    n = rotor.number_dof
    tx, tz, ta, tb = (np.zeros(rotor.ndof) for _ in range(4))
    for i, z in enumerate(rotor.nodes_pos):
        tx[n * i + 0] = 1.0
        ta[n * i + 1] = -(z - z0)  # rotation (1, 0, 0) about the node: y = −(z − z0)
        ta[n * i + 3] = 1.0
        tb[n * i + 0] = z - z0  # rotation (0, 1, 0): x = z − z0
        tb[n * i + 4] = 1.0
    M, G = rotor.M(), rotor.G()
    mass = float(tx @ M @ tx)
    first = float(tx @ M @ tb)  # Σ m·(z − z0): the axial first moment
    tilt = float(ta @ M @ ta)
    polar = abs(float(ta @ G @ tb))
    return mass, first, tilt, polar


_RIGID = None


def tubdrum_dict() -> dict:
    """Our machine equal to ROSS's shaft + disk (+ a tiny tub at the disk node)."""
    global _RIGID
    if _RIGID is None:
        _RIGID = rigid_properties(ross_rotor())
    mass, first, tilt, polar = _RIGID
    j = TUB["inertia"]
    m2 = mass - TUB["mass"]
    yd = first / m2
    ja = tilt - j - m2 * yd * yd
    springs, dampers = [], []
    for i, b in enumerate(BEARINGS):
        springs.append({"name": f"bearing {i} k", "attach": [0.0, b["y"], 0.0], "components": list(b["k"])})
        dampers.append({"name": f"bearing {i} c", "attach": [0.0, b["y"], 0.0], "components": list(b["c"])})
    return {
        "name": "rigid rotor on two bearings (ROSS comparison)",
        "tub": {"mass": TUB["mass"], "inertia": [j, j, j]},
        "drum": {"mass": m2, "inertia": {"transverse": ja, "polar": polar}, "axis": [0.0, 0.0], "center": yd},
        "unbalance": [dict(UNBALANCE)],
        "spring": springs,
        "damper": dampers,
        "probe": [{"name": "unbalance plane", "point": [0.0, UNBALANCE["axial"], 0.0]}],
    }


def tubdrum_machine():
    import tubdrum

    return tubdrum.Machine.from_dict(tubdrum_dict())


def ross_unbalance_node():
    zs, ys = _node_positions()
    return ys.index(UNBALANCE["axial"])


def ross_campbell(speeds, n_freq=4):
    """Damped natural frequencies (rad/s) (k, n_freq) of a freshly built rotor (ROSS MAC tracking)."""
    rotor = ross_rotor()
    cb = rotor.run_campbell(np.asarray(speeds, float), frequencies=n_freq)
    return np.asarray(cb.wd)


def ross_modes(speed, n=5):
    """Eigenvalues with Im > 0 at one speed, ascending Im, with ROSS whirl values (0 forward, 1 backward)."""
    rotor = ross_rotor()
    modal = rotor.run_modal(speed=speed, num_modes=2 * (n + 2))
    return modal.evalues[:n], np.asarray(modal.whirl_values()[:n])


def ross_unbalance(speeds):
    """Complex (k, 3) displacement of the unbalance plane in our axes (x, y, z), from ROSS."""
    rotor = ross_rotor()
    node = ross_unbalance_node()
    res = rotor.run_unbalance_response(node=node, unbalance_magnitude=UNBALANCE["amount"],
                                       unbalance_phase=np.radians(UNBALANCE["phase_deg"]),
                                       frequency=np.asarray(speeds, float))
    n = rotor.number_dof
    fr = res.forced_resp  # (ndof, k)
    xr, yr, zr = fr[n * node + 0], fr[n * node + 1], fr[n * node + 2]
    return np.stack([xr, zr, -yr], axis=1)  # our (x, y, z) = ROSS (x, z, −y)
