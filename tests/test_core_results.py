"""Every `_core` call returns what its stub says: the TypedDict result types of `_core.pyi` name
exactly the keys the extension returns, nested ones included. A new call that returns a result type
must be added to CALLS below, or the coverage test fails."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import tubdrum
from tubdrum import _core

STUB = Path(tubdrum.__file__).with_name("_core.pyi")
SPEEDS = np.linspace(1.0, 130.0, 7)
FRONT = np.array([[0.0, 0.175, 0.3]])


def _typed_dicts() -> dict[str, tuple[dict[str, str], bool]]:
    """TypedDict name -> ({key: annotation source}, total), bases' keys included."""
    tree = ast.parse(STUB.read_text())
    raw = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            bases = [ast.unparse(b) for b in node.bases]
            total = all(not (k.arg == "total" and isinstance(k.value, ast.Constant) and k.value.value is False)
                        for k in node.keywords)
            keys = {n.target.id: ast.unparse(n.annotation) for n in node.body
                    if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)}
            raw[node.name] = (bases, keys, total)
    out = {}

    def resolve(name):
        bases, keys, total = raw[name]
        merged = {}
        for b in bases:
            if b in raw:
                merged.update(resolve(b)[0])
        merged.update(keys)
        return merged, total

    for name, (bases, _, _) in raw.items():
        if "TypedDict" in bases or any(b in raw and _is_td(b, raw) for b in bases):
            out[name] = resolve(name)
    return out


def _is_td(name, raw) -> bool:
    bases = raw[name][0]
    return "TypedDict" in bases or any(b in raw and _is_td(b, raw) for b in bases)


TYPED = _typed_dicts()


def _returns() -> dict[str, str]:
    """'function' or 'Class.method' -> the TypedDict its stub returns (directly or as list[...])."""
    tree = ast.parse(STUB.read_text())
    out = {}

    def visit(fn, prefix=""):
        if fn.returns is None:
            return
        ann = ast.unparse(fn.returns).strip("'\"")
        inner = ann[5:-1] if ann.startswith("list[") else ann
        if inner in TYPED:
            out[prefix + fn.name] = ann

    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            visit(node)
        if isinstance(node, ast.ClassDef):
            for f in node.body:
                if isinstance(f, ast.FunctionDef):
                    visit(f, node.name + ".")
    return out


def _check(value, ann: str, where: str):
    ann = ann.strip("'\"")
    if ann.startswith("list[") and ann[5:-1] in TYPED:
        assert isinstance(value, list), where
        for i, v in enumerate(value):
            _check(v, ann[5:-1], f"{where}[{i}]")
        return
    if ann.startswith("Optional[") and ann[9:-1] in TYPED:
        if value is None:
            return
        ann = ann[9:-1]
    if ann not in TYPED:
        if "Array" in ann:
            assert isinstance(value, np.ndarray), f"{where}: {type(value).__name__}, stub says {ann}"
        return
    keys, total = TYPED[ann]
    assert isinstance(value, dict), f"{where}: {type(value).__name__}, stub says {ann}"
    got, want = set(value), set(keys)
    if total:
        assert got == want, f"{where} ({ann}): extra {sorted(got - want)}, missing {sorted(want - got)}"
    else:
        assert got <= want and got, f"{where} ({ann}): extra {sorted(got - want)}"
    for k in got:
        _check(value[k], keys[k], f"{where}.{k}")


def _machines():
    ref = tubdrum.reference_machine()
    balls = tubdrum.Machine.from_dict({**ref.to_dict(), "balancer": [
        {"kind": "ball", "mass": 1.0, "radius": 0.25, "axial": 0.0, "drag": 0.05, "count": 2, "ball_diameter": 0.02}]})
    return ref._native, tubdrum.shipped_machine("hanging")._native, tubdrum.shipped_machine("friction")._native, balls._native


REF, HANG, FRIC, BALLS = _machines()
_RAMP = [(0.0, 0.0), (0.5, 60.0)]


def _estimator_inputs():
    """Four measurements: two displacement sensors at the front and back, two speeds each."""
    pts = np.array([[0.0, 0.3, 0.3], [0.0, -0.3, 0.3]] * 2)
    dirs = np.array([[1.0, 0.0, 0.0]] * 4)
    w = np.array([60.0, 60.0, 90.0, 90.0])
    amps = np.array([1e-4 + 2e-5j, 8e-5 - 1e-5j, 2e-4 + 1e-5j, 1.5e-4 + 3e-5j])
    return _core.FirmwareEstimator(REF), pts, dirs, w, amps


STOPS = _core.Machine.from_dict({**REF.to_dict(), "stop": [
    {"attach": [0.0, 0.3, 0.0], "clearance": 0.03, "direction": "radial", "stiffness": 1e5}]})

CAB = tubdrum.shipped_machine("cabinet")._native

CALLS = {
    "cabinet_matrices": lambda: _core.cabinet_matrices(CAB, 10.0),
    "cabinet_simulate": lambda: _core.cabinet_simulate(CAB, "linear", [(0.0, 0.0), (0.2, 20.0)], 0.2, 1e-3, 10),
    "cabinet_static": lambda: _core.cabinet_static(CAB),
    "cabinet_undamped_modes": lambda: _core.cabinet_undamped_modes(CAB),
    "cabinet_modes": lambda: _core.cabinet_modes(CAB, 60.0),
    "cabinet_campbell": lambda: _core.cabinet_campbell(CAB, SPEEDS),
    "cabinet_response": lambda: _core.cabinet_response(CAB, SPEEDS),
    "cabinet_forces": lambda: _core.cabinet_forces(CAB, SPEEDS, _core.cabinet_response(CAB, SPEEDS)["q"]),
    "cabinet_walking": lambda: _core.cabinet_walking(CAB, SPEEDS),
    "Machine.matrices": lambda: REF.matrices(),
    "Machine.undamped_modes": lambda: REF.undamped_modes(),
    "Machine.info": lambda: REF.info(),
    "Machine.static_equilibrium": lambda: HANG.static_equilibrium(),
    "modes": lambda: _core.modes(REF, 50.0),
    "campbell": lambda: _core.campbell(REF, SPEEDS),
    "connectivity": lambda: _core.connectivity(REF),
    "unbalance_response": lambda: _core.unbalance_response(REF, SPEEDS),
    "support_amplitudes": lambda: _core.support_amplitudes(REF, SPEEDS, _core.unbalance_response(REF, SPEEDS)["q"]),
    "harmonic_balance": lambda: _core.harmonic_balance(FRIC, SPEEDS),
    "harmonic_balance_batch": lambda: _core.harmonic_balance_batch([FRIC], SPEEDS),
    "multi_harmonic_balance": lambda: _core.multi_harmonic_balance(FRIC, SPEEDS, 2),
    "sweep": lambda: _core.sweep(REF, ["drum.center"], SPEEDS, grid=[[0.0, 0.05]]),
    "transient_simulate": lambda: _core.transient_simulate(REF, "linear", _RAMP, 0.5),
    "transient_linear_outputs": lambda: _core.transient_linear_outputs(
        REF, *(lambda d: (d["q"], d["qdot"]))(_core.transient_simulate(REF, "linear", _RAMP, 0.5))),
    "clearance_margins": lambda: _core.clearance_margins(STOPS, SPEEDS, np.zeros((len(SPEEDS), 1, 3), complex)),
    "clearance_periodic": lambda: _core.clearance_periodic(STOPS, SPEEDS, np.zeros((len(SPEEDS), 1, 3, 3), complex)),
    "clearance_linear": lambda: _core.clearance_linear(STOPS, SPEEDS),
    "balancer_devices": lambda: _core.balancer_devices(BALLS),
    "balancer_steady_state": lambda: _core.balancer_steady_state(BALLS, 120.0),
    "balancer_simulate": lambda: _core.balancer_simulate(BALLS, "linear", _RAMP, 0.5),
    "audit_geometry": lambda: _core.audit_geometry(REF),
    "audit_run": lambda: _core.audit_run(REF, FRONT, SPEEDS),
    "evaluate_layouts": lambda: _core.evaluate_layouts(REF, ["drum.center"], np.array([[0.0], [0.05]]), FRONT, SPEEDS),
    "FirmwareDemodulator.process": lambda: _core.FirmwareDemodulator(1e-3).process(
        np.sin(np.linspace(0.0, 60.0, 2000)), np.linspace(0.0, 60.0, 2000)),
    "FirmwareEstimator.estimate": lambda: (lambda e, p, d, w, a: e.estimate(
        p, d, ["displacement"] * 4, w, a, np.full(a.shape, 1e-6), [-0.1, 0.1]))(*_estimator_inputs()),
    "FirmwareEstimator.safe_top_speed": lambda: _core.FirmwareEstimator(REF).safe_top_speed(
        np.array([0.1 + 0.0j, 0.05 + 0.0j]), [-0.1, 0.1], [0.0, 0.175, 0.3], 0.02, 1e4, 125.0),
}

RETURNS = _returns()


def test_every_result_type_is_exercised():
    assert set(RETURNS) == set(CALLS), f"stubbed but not called: {sorted(set(RETURNS) - set(CALLS))}; " \
                                       f"called but not stubbed with a result type: {sorted(set(CALLS) - set(RETURNS))}"


def test_no_untyped_results_left():
    """Only scenario dicts (the schema's own shape) stay dict[str, Any]."""
    untyped = [ln.strip() for ln in STUB.read_text().splitlines() if "-> dict[str, Any]" in ln or "-> list[dict[str, Any]]" in ln]
    assert all("to_dict" in ln for ln in untyped), untyped


@pytest.mark.parametrize("name", sorted(CALLS))
def test_result_keys_match_the_stub(name):
    _check(CALLS[name](), RETURNS[name], name)
