"""The `tubdrum` command: every subcommand in text and --json, exit codes, bad scenarios."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import tubdrum
from tubdrum.cli import main

REF = tubdrum.reference_path()


def run(*args, cwd=None):
    """Runs the CLI in a subprocess (as a user would) and returns (rc, stdout, stderr)."""
    p = subprocess.run([sys.executable, "-m", "tubdrum", *args], capture_output=True, text=True, cwd=cwd,
                       env={**os.environ, "MPLBACKEND": "Agg"}, timeout=600)
    return p.returncode, p.stdout, p.stderr


def test_help_has_examples():
    rc, out, _ = run("--help")
    assert rc == 0 and "examples:" in out
    for cmd in ("check", "modes", "campbell", "frf", "simulate", "audit", "optimize", "montecarlo", "paper", "report", "demo"):
        rc, out, _ = run(cmd, "--help")
        assert rc == 0 and "example:" in out, cmd


def test_no_command_is_usage_error():
    assert run()[0] == 2
    assert run("frobnicate")[0] == 2


@pytest.mark.parametrize("cmd,keys", [
    (["check", REF], ["total_mass_kg", "center_of_mass_m", "natural_frequencies_hz", "stiffness_center_m"]),
    (["modes", REF, "--speed", "1200"], ["undamped", "at_speed"]),
    (["campbell", REF, "--speeds", "0:1200:201"], ["speeds_rpm", "frequencies_hz", "critical_speeds"]),
    (["frf", REF, "--speeds", "10:1200:301"], ["points", "support_force_peaks_n", "amplitude"]),
    (["audit", REF], ["rules"]),
])
def test_json_outputs(cmd, keys):
    rc, out, err = run(*cmd, "--json")
    assert rc == 0, err
    data = json.loads(out)
    for k in keys:
        assert k in data, (k, list(data))


def test_units_switch():
    rc, out, _ = run("campbell", REF, "--speeds", "0:20:201", "--hz", "--json")
    assert rc == 0
    data = json.loads(out)
    assert "speeds_hz" in data and data["speeds_hz"][-1] == pytest.approx(20.0)
    rc, out, _ = run("frf", REF, "--speeds", "1:125:101", "--rad-s", "--json")
    assert rc == 0 and "peak_x_speed_rad_s" in json.loads(out)["points"][0]


def test_text_outputs_read_well():
    rc, out, _ = run("check", REF)
    assert rc == 0 and "total mass" in out and "kg" in out
    rc, out, _ = run("frf", REF, "--point", "front edge top", "--ptp", "--speeds", "10:1200:201")
    assert rc == 0 and "peak-to-peak" in out and "mm" in out and "rpm" in out


def test_csv_and_plot(tmp_path):
    rc, _, err = run("frf", REF, "--speeds", "10:1200:101", "--csv", str(tmp_path / "csv"), "--plot", str(tmp_path / "png"), "--svg")
    assert rc == 0, err
    assert list((tmp_path / "csv").glob("*.csv"))
    assert (tmp_path / "png" / "response.png").exists() and (tmp_path / "png" / "response.svg").exists()


BAD = {
    "negative-mass": ("[tub]\nmass = -1.0\ninertia = [1.0, 1.0, 1.0]\n[drum]\nmass = 1.0\ninertia = {transverse = 0.1, polar = 0.2}\n", "tub.mass"),
    "unknown-key": ("[tub]\nmass = 1.0\ninertia = [1.0, 1.0, 1.0]\nmas = 2\n[drum]\nmass = 1.0\ninertia = {transverse = 0.1, polar = 0.2}\n", "tub.mas"),
    "nan": ("[tub]\nmass = nan\ninertia = [1.0, 1.0, 1.0]\n[drum]\nmass = 1.0\ninertia = {transverse = 0.1, polar = 0.2}\n", "tub.mass"),
    "not-toml": ("[tub\n", "TOML"),
    "zero-anchor": ("[tub]\nmass = 1.0\ninertia = [1.0, 1.0, 1.0]\n[drum]\nmass = 1.0\ninertia = {transverse = 0.1, polar = 0.2}\n"
                    "[[spring]]\nattach = [0,0,0]\nanchor = [0,0,0]\nstiffness = 1.0\n", "spring[0].anchor"),
}


@pytest.mark.parametrize("case", sorted(BAD))
@pytest.mark.parametrize("cmd", ["check", "modes", "frf", "audit"])
def test_bad_scenario_exit_2_names_field(tmp_path, case, cmd):
    text, field = BAD[case]
    f = tmp_path / "bad.toml"
    f.write_text(text)
    rc, out, err = run(cmd, str(f))
    assert rc == 2, (rc, out, err)
    assert field in err and "Traceback" not in err


def test_bad_arguments_exit_2(tmp_path):
    assert run("frf", REF, "--speeds", "100:10")[0] == 2
    assert run("frf", REF, "--point", "nowhere")[0] == 2
    assert run("campbell", REF, "--speeds", "a:b")[0] == 2


def test_missing_file_exit_2(tmp_path):
    rc, _, err = run("check", str(tmp_path / "none.toml"))
    assert rc == 2 and "cannot read" in err


def test_demo_in_clean_directory(tmp_path):
    rc, out, err = run("demo", cwd=tmp_path)
    assert rc == 0, err
    assert "natural frequencies" in out and "critical speeds" in out and "peak amplitude" in out
    assert (tmp_path / "tubdrum-demo" / "report.html").exists()
    rc, out, _ = run("demo", "--json", cwd=tmp_path)
    data = json.loads(out)
    assert {"natural_frequencies_hz", "critical_speeds_rpm", "peak_amplitude_mm", "audit"} <= set(data)


# ----------------------------------------------------------------------------- hostile-user classes
def _write(tmp_path, d, name="m.toml"):
    f = tmp_path / name
    f.write_text(tubdrum.Machine.from_dict(d).to_toml())
    return str(f)


def _ref_dict():
    import copy

    return copy.deepcopy(tubdrum.reference_machine().to_dict())


def test_audit_and_check_without_unbalance_exit_0(tmp_path):
    d = _ref_dict()
    d.pop("unbalance")
    f = _write(tmp_path, d)
    for cmd in (["audit", f], ["audit", f, "--json"], ["check", f], ["frf", f, "--speeds", "10:1200:51"]):
        rc, out, err = run(*cmd)
        assert rc == 0 and "Traceback" not in err, (cmd, rc, err)
        assert "nan" not in out.lower(), out
    rc, out, _ = run("audit", f)
    assert "no unbalance" in out


def test_machine_without_springs_check_and_simulate(tmp_path):
    d = _ref_dict()
    d.pop("spring")
    f = _write(tmp_path, d)
    rc, out, err = run("check", f)
    assert rc == 0, err
    assert "nan" not in out.lower() and "stiffness centre  none" in out
    assert "warning: unsupported rigid-body motion" in out
    rc, out, err = run("check", f, "--json")
    assert rc == 0 and json.loads(out)["stiffness_center_m"] is None
    rc, out, err = run("audit", f, "--json")
    assert rc == 0, err
    assert any("rigid-body" in w for w in json.loads(out)["warnings"])
    rc, out, err = run("simulate", f, "--ramp", "5:1200")
    assert rc == 0, err
    assert "warning: unsupported rigid-body motion" in out


def test_report_without_profile(tmp_path):
    d = _ref_dict()
    d["operation"].pop("profile")
    f = _write(tmp_path, d)
    rc, out, err = run("report", f, "-o", str(tmp_path / "rep"))
    assert rc == 0, err
    page = (tmp_path / "rep" / "report.html").read_text()
    assert "no run-up is simulated" in page and "could not be computed" not in page
    rc, _, err = run("simulate", f)
    assert rc == 2 and "--ramp" in err


def test_t_end_zero_is_refused_not_ignored():
    rc, _, err = run("simulate", REF, "--t-end", "0")
    assert rc == 2 and "--t-end" in err


def test_speed_beyond_range_names_the_option_and_the_file_field(tmp_path):
    rc, _, err = run("frf", REF, "--speeds", "0:1e9:11")
    assert rc == 2 and err.count("--speeds") >= 1 and "validated range" in err
    f = tmp_path / "fast.toml"
    f.write_text(tubdrum.reference_machine().to_toml().replace("speed_rpm = [0, 1200]", "speed_rpm = [0, 1000000000.0]")
                 .replace("speed_rpm = [0.0, 1200.0]", "speed_rpm = [0, 1000000000.0]"))
    rc, _, err = run("check", str(f))
    assert rc == 2 and "operation.speed_rpm[1]" in err, err


def test_frf_coarse_grid_reports_the_refined_peak():
    rc, out, err = run("frf", REF, "--speeds", "0:1200:5", "--json", "--point", "front edge top")
    assert rc == 0, err
    coarse = json.loads(out)["points"][0]["peak_x_mm"]
    rc, out, err = run("frf", REF, "--speeds", "0:1200:20001", "--json", "--point", "front edge top")
    fine = json.loads(out)["points"][0]["peak_x_mm"]
    # the example: the grid alone gave 3.3 mm at 5 speeds, against 15.3 mm; refined, the
    # 5-speed answer agrees with the 20001-speed one (itself refined; grid step 0.06 rpm)
    assert coarse == pytest.approx(fine, rel=1e-3) and fine > 15.0


def test_frf_multi_harmonic_balance_names_its_model_and_matches_the_api():
    rc, out, err = run("frf", "friction", "--balance-harmonics", "3", "--speeds", "280:300:3", "--json",
                       "--point", "front edge top")
    assert rc == 0, err
    d = json.loads(out)
    assert d["model"] == "harmonic-balance" and "large-motion model, 3 harmonics" in d["structure"]
    m = tubdrum.shipped_machine("friction")
    r = m.unbalance_response(tubdrum.rpm(np.linspace(280.0, 300.0, 3)), model="harmonic-balance", harmonics=3)
    np.testing.assert_allclose(d["path"]["amplitude_mm"], np.abs(r.at("front edge top")) * 1e3, rtol=1e-12)
    rc, _, err = run("frf", "reference", "--model", "linear", "--balance-harmonics", "3")
    assert rc != 0 and "--balance-harmonics" in err and "Traceback" not in err
    # the text says the amplitudes' size in the large-motion model's own words, with no advice to
    # switch to the model that produced them; the first-harmonic balance points to it
    rc, out, err = run("frf", "friction", "--balance-harmonics", "3", "--speeds", "85:95:3")
    assert rc == 0, err
    assert "large-motion model: element strain" in out and "use the nonlinear model" not in out
    rc, out, err = run("frf", "friction", "--speeds", "85:95:3")
    assert rc == 0, err
    assert "linear model: element strain" in out and "--balance-harmonics 7" in out


def test_demo_and_audit_name_their_measures():
    from tubdrum.report import demo_summary

    s = demo_summary(tubdrum.reference_machine())
    assert "largest single-direction 0-peak amplitude" in s["text"]
    assert "orbit semi-major axis" in s["text"]
    # the orbit's semi-major axis bounds every single direction: max_t |Re(v e^{iωt})| ≥ max_j |v_j|
    assert s["peak_orbit_semi_major_axis_mm"] >= s["peak_amplitude_mm"]
    rc, out, _ = run("audit", REF)
    assert rc == 0 and "orbit semi-major axis" in out


def test_paper_on_another_machine_states_its_own_provenance(tmp_path):
    d = _ref_dict()
    d["name"] = "my machine"
    d["unbalance"][0]["amount"] = 0.3
    f = _write(tmp_path, d)
    rc, out, err = run("paper", f, "-o", str(tmp_path / "paper"))
    assert rc == 0, err
    geo = (tmp_path / "paper" / "geometry.txt").read_text()
    assert "reference.toml" not in geo and "12.5 kg x 14.8 mm" not in geo
    assert f in geo and "U = 300 g m" in geo
    assert "the geometry is the scenario's" in out


def test_undamped_layout_warned_and_no_negative_zero(tmp_path):
    d = _ref_dict()
    d.pop("damper")
    f = _write(tmp_path, d)
    rc, out, err = run("campbell", f, "--speeds", "0:1200:201")
    assert rc == 0, err
    assert "ζ = 0.000" in out and "-0.000" not in out
    rc, out, err = run("modes", f, "--speed", "600")
    assert rc == 0 and "-0.0000" not in out, out
    rc, out, err = run("frf", f, "--speeds", "10:1200:301")
    assert rc == 0, err
    assert "warning: low damping" in out and "warning: beyond the linear range" in out
    rc, out, err = run("frf", f, "--speeds", "10:1200:301", "--json")
    assert any("low damping" in w for w in json.loads(out)["warnings"])


def test_report_shows_warnings(tmp_path):
    d = _ref_dict()
    d.pop("spring")
    f = _write(tmp_path, d)
    rc, _, err = run("report", f, "-o", str(tmp_path / "rep"))
    assert rc == 0, err
    page = (tmp_path / "rep" / "report.html").read_text()
    assert "<b>Warnings</b>" in page and "unsupported rigid-body motion" in page
