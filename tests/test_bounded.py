"""Hostile reads and oversized inputs end quickly in bounded memory: each case runs in a fresh
subprocess under ``resource.setrlimit(RLIMIT_AS, ...)`` and a wall-clock timeout, and must end in
a ScenarioError (API) or exit code 2 (CLI), never a hang, a MemoryError or a kill.

The address-space limit is the baseline of the Python process after importing tubdrum (VmSize,
read from /proc/self/status: ≈150 MB on the 2-core test machine) plus a margin of 300 MB, far less
than the 11 GB `tubdrum check /dev/zero` grew to, or the 2.7 GB a 50 MB array took to refuse,
before the limits. (Measured on 2026-12-16: each refusal takes < 6 ms and leaves the peak RSS
within 1.1 MB of the baseline.)
"""

import os
import subprocess
import sys
import textwrap

import pytest

MARGIN = 300 * 2**20
TIMEOUT_S = 60

PRELUDE = """
import resource, sys, time
import numpy as np
import tubdrum
from tubdrum.cli import main
def vm():
    with open('/proc/self/status') as f:
        for line in f:
            if line.startswith('VmSize:'):
                return int(line.split()[1]) * 1024
limit = vm() + {margin}
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
t0 = time.perf_counter()
"""


def _run(body: str, tmp_path):
    code = PRELUDE.format(margin=MARGIN) + textwrap.dedent(body) + "\nprint('elapsed', time.perf_counter() - t0)\n"
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=TIMEOUT_S, cwd=tmp_path,
                       env={**os.environ, "MPLBACKEND": "Agg", "RAYON_NUM_THREADS": "2"})
    assert p.returncode == 0, (p.returncode, p.stdout[-2000:], p.stderr[-2000:])
    elapsed = float(p.stdout.split("elapsed")[-1])
    assert elapsed < 10.0, elapsed  # each refusal is a stat and a size check, or a length check: milliseconds
    return p.stdout


LOAD_CASES = {
    "dev-zero": "'/dev/zero'",
    "dev-urandom": "'/dev/urandom'",
    "fifo": "__import__('os').mkfifo('p.toml') or 'p.toml'",
    "directory": "'.'",
    "60-MB-file": "open('big.toml', 'w').write('name = \"' + 'x' * 60_000_000 + '\"\\n') and 'big.toml'",
}


@pytest.mark.parametrize("case", sorted(LOAD_CASES))
def test_load_is_bounded(tmp_path, case):
    out = _run(f"""
        path = {LOAD_CASES[case]}
        try:
            tubdrum.load(path)
            raise SystemExit('accepted')
        except tubdrum.ScenarioError as e:
            print('refused:', e)
    """, tmp_path)
    assert "refused:" in out


@pytest.mark.parametrize("case", ["dev-zero", "dev-urandom", "fifo"])
def test_cli_check_is_bounded(tmp_path, case):
    out = _run(f"""
        path = {LOAD_CASES[case]}
        rc = main(['check', path])
        print('rc', rc)
    """, tmp_path)
    assert "rc 2" in out


DICT_CASES = {
    # 3 125 000 x 2 float64 = 50 MB
    "numpy-50MB-profile": "d['operation']['profile'] = np.zeros((3_125_000, 2))",
    "list-1e6-inertia": "d['tub']['inertia'] = [1.0] * 1_000_000",
    "string-50MB-name": "d['name'] = 'x' * 50_000_000",
    "toml-text-50MB": "d = 'name = \"' + 'x' * 50_000_000 + '\"'",
}


@pytest.mark.parametrize("case", sorted(DICT_CASES))
def test_oversized_dicts_and_text_refused_cheaply(tmp_path, case):
    out = _run(f"""
        d = tubdrum.reference_machine().to_dict()
        {DICT_CASES[case]}
        try:
            tubdrum.Machine.from_toml(d) if isinstance(d, str) else tubdrum.Machine.from_dict(d)
            raise SystemExit('accepted')
        except tubdrum.ScenarioError as e:
            print('refused:', str(e)[:200])
    """, tmp_path)
    assert "refused:" in out


API_CASES = {
    # broadcast views: 10^8 speeds that take no memory in the caller, so only tubdrum's own use counts
    "response-1e8-speeds": "m.unbalance_response(np.broadcast_to(np.float64(10.0), (100_000_000,)))",
    "campbell-1e7-speeds": "m.campbell(np.broadcast_to(np.float64(10.0), (10_000_000,)))",
    "sweep-grid-1e8-variants": "m.sweep({'drum.center': np.linspace(0, 0.01, 10_000), 'spring[*].stiffness': np.linspace(1e3, 2e3, 10_000)}, [10.0])",
    "monte-carlo-1e9-samples": "m.monte_carlo(1_000_000_000, {'unbalance[0].amount': ('uniform', 0.0, 0.3)}, [10.0])",
    "simulate-1e9-s": "m.simulate(tubdrum.Profile.ramp(1e9, 100.0), 1e9)",
    "newmark-1e10-steps": "m.simulate(10.0, 10.0, method='newmark', step=1e-9)",
}


@pytest.mark.parametrize("case", sorted(API_CASES))
def test_huge_requests_refused_up_front(tmp_path, case):
    out = _run(f"""
        m = tubdrum.reference_machine()
        try:
            {API_CASES[case]}
            raise SystemExit('accepted')
        except tubdrum.ResourceError as e:
            print('refused:', str(e)[:200])
    """, tmp_path)
    assert "refused:" in out and ("GB" in out or "limit" in out)


def test_cli_montecarlo_1e9_samples_exit_2(tmp_path):
    out = _run("""
        rc = main(['montecarlo', 'reference', '--samples', '1000000000', '--vary', 'unbalance[0].amount=uniform(0,0.3)'])
        print('rc', rc)
    """, tmp_path)
    assert "rc 2" in out
