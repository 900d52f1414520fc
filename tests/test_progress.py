"""Progress of long in-process calls (sweeps, Monte Carlo, Campbell): the Rust call reports its
finished variants / speeds to a callback while it runs (with the GIL, every 20 ms), ending at the
total; tqdm draws it when asked; an exception in the callback stops the call and propagates."""

import numpy as np
import pytest

import tubdrum
from tubdrum import _core

W = tubdrum.rpm(np.linspace(20.0, 1200.0, 1000))


def test_sweep_reports_finished_variants_up_to_the_total(ref):
    seen = []
    n = 20000   # 2e7 variant-speeds: about a second, so the poll reports many times
    d = _core.sweep(ref._native, ["drum.center"], W, grid=[list(np.linspace(0.0, 0.09, n))], progress=seen.append)
    assert d["values"].shape[0] == n
    assert seen and seen[-1] == n, seen[-5:]
    assert all(a <= b for a, b in zip(seen, seen[1:])), "progress went backwards"
    assert len(seen) >= 2, "only the final report arrived: no report while running"


def test_campbell_reports_finished_speeds(ref):
    seen = []
    speeds = np.linspace(0.0, 130.0, 20000)
    _core.campbell(ref._native, speeds, [1.0], "schur", progress=seen.append)
    assert seen[-1] == len(speeds)
    assert all(a <= b for a, b in zip(seen, seen[1:]))


def test_an_exception_in_the_callback_stops_the_call(ref):
    class Stop(Exception):
        pass

    def cb(done):
        if done > 0:
            raise Stop(done)

    with pytest.raises(Stop):
        _core.sweep(ref._native, ["drum.center"], W, grid=[list(np.linspace(0.0, 0.09, 200000))], progress=cb)
    # and the machine is unharmed
    a = ref.sweep({"drum.center": [0.0, 0.05]}, W)
    b = ref.sweep({"drum.center": [0.0, 0.05]}, W)
    np.testing.assert_array_equal(a.values, b.values)


def test_progress_true_draws_a_tqdm_bar(ref, capsys):
    pytest.importorskip("tqdm")
    ref.sweep({"drum.center": np.linspace(0.0, 0.09, 5000)}, W, progress=True)
    err = capsys.readouterr().err
    assert "tubdrum sweep" in err and "/5000 " in err, err[-500:]   # drawn against the total
    ref.monte_carlo(3000, {"unbalance[0].amount": ("uniform", 0.0, 0.3)}, W, progress=True)
    err = capsys.readouterr().err
    assert "tubdrum monte-carlo" in err and "/3000 " in err, err[-500:]
    ref.sweep({"drum.center": np.linspace(0.0, 0.09, 5000)}, W, progress=False)
    assert "tubdrum" not in capsys.readouterr().err
