"""The paper's qualitative findings, asserted on the reference machine in the paper projection
(its geometry is assumed: the paper publishes none)."""

import numpy as np
import pytest

import tubdrum
from tubdrum.paper import angled_elements, lc_changes, paper_machine, run_studies, stiffness_center_y
from tubdrum.units import COORDINATES

W = tubdrum.rpm(np.linspace(20.0, 1200.0, 800))
W_TOP = tubdrum.rpm(1200.0)
Y_D = np.linspace(0.0, 0.09, 7)


@pytest.fixture(scope="module")
def pm():
    return paper_machine(tubdrum.reference_machine())


def peak(m, coord, speeds=W):
    return np.abs(m.unbalance_response(speeds).q[:, COORDINATES.index(coord)]).max()


def test_paper_machine_uses_the_papers_projection(pm):
    d = pm.to_dict()
    for kind in ("spring", "damper"):
        for e in d[kind]:
            if "angle_deg" in e:
                assert e["projection"] == "paper"
                assert "lateral_stiffness" not in e and "lateral_damping" not in e
    assert pm.uses_paper_projection
    # the assumed geometry puts the stiffness centre at O (l_c = 0): the studies start there
    assert abs(stiffness_center_y(pm)) < 1e-6


def test_raising_y_d_raises_angular_and_longitudinal_peaks_not_lateral_supercritical(pm):
    # the drum's centre and its unbalance plane move together (the unbalance has no `axial`)
    assert "axial" not in pm.to_dict()["unbalance"][0]
    peaks = {c: [] for c in ("y", "alpha", "gamma")}
    top = []
    for yd in Y_D:
        m = pm.with_changes({"drum.center": float(yd)})
        for c in peaks:
            peaks[c].append(peak(m, c))
        top.append(np.abs(m.unbalance_response([W_TOP]).q[0, [0, 2]]))
    for c, v in peaks.items():
        assert np.all(np.diff(v) > 0), f"peak {c} must rise with y_D: {v}"
    # lateral (x, z of the tub) at 1200 rpm: almost unchanged (< 10 %)
    top = np.array(top)
    assert np.all(np.abs(top / top[0] - 1.0) < 0.10), top


def test_rotating_springs_and_dampers_raises_front_edge_longitudinal_at_y_d_max(pm):
    m = pm.with_changes({"drum.center": 0.09})
    elems = angled_elements(m)
    assert elems == ["spring[0]", "spring[1]", "damper[0]", "damper[1]"]
    sw = m.sweep([{f"{e}.rotation_deg": phi for e in elems} for phi in np.linspace(0.0, 3.0, 7)], W)
    y = sw.column("y")
    assert np.all(np.diff(y) > 0), y


def test_stiffness_centre_off_the_centre_of_mass_raises_the_angular_response(pm):
    m = pm.with_changes({"drum.center": 0.0})
    lcs = np.array([-0.06, -0.03, 0.0, 0.015, 0.03, 0.06, 0.09])
    rows = [lc_changes(m, lc) for lc in lcs]
    # lc_changes puts the vertical stiffness axis where asked (independent check via the matrices)
    for lc, ch in zip(lcs, rows):
        assert stiffness_center_y(m.with_changes(ch)) == pytest.approx(lc, abs=1e-9)
    sw = m.sweep(rows, W, output="q")
    alpha, gamma = sw.column("alpha"), sw.column("gamma")
    i0 = int(np.argmin(np.abs(lcs)))
    # l_c > 0 raises it monotonically ...
    assert np.all(np.diff(alpha[i0:]) > 0) and np.all(np.diff(gamma[i0:]) > 0)
    # ... and l_c -> 0 lowers it: the smallest angular response is at l_c = 0, from either side
    assert np.argmin(alpha) == i0 and np.argmin(gamma) == i0
    assert alpha[i0] < 0.2 * alpha[-1]


def test_run_studies_writes_every_figure_family(tmp_path):
    res = run_studies(tmp_path, n_speeds=120)
    names = {p.split("/")[-1] for p in res["files"]}
    for stem in ("fig05_lateral", "fig06_longitudinal_yD", "fig07_all_yD0", "fig08_all_yD90",
                 "fig10_vertical_rotation", "fig11_longitudinal_rotation", "lc_study"):
        assert f"{stem}.png" in names and f"{stem}.csv" in names
        head = (tmp_path / f"{stem}.csv").read_text().splitlines()[0]
        assert "paper projection" in head and "assumed geometry" in head
        assert (tmp_path / f"{stem}.png").stat().st_size > 20_000
    assert "assumed" in (tmp_path / "geometry.txt").read_text()
    f = res["findings"]
    assert f["fig06_monotonic_y_alpha_gamma"] and f["fig11_monotonic"]
    data = np.loadtxt(tmp_path / "fig06_longitudinal_yD.csv", delimiter=",")
    assert data.shape == (120, 8)
