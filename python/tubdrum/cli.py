"""The ``tubdrum`` command.

Exit codes: 0 success; 2 usage error or bad scenario (the message names the field); 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from . import errors

EPILOG_DEMO = "example:\n  tubdrum demo            # the reference machine, summary and report in ./tubdrum-demo/"
EPILOG_CHECK = "example:\n  tubdrum check machines/reference.toml --json"


def _machine(path):
    from .machine import load, reference_machine

    return reference_machine() if path in (None, "reference") else load(path)


def _fmt_matrix(a: np.ndarray, name: str) -> str:
    rows = [f"{name} ="]
    for r in a:
        rows.append("  [" + " ".join(f"{v:11.4g}" for v in r) + " ]")
    return "\n".join(rows)


def _check_summary(m) -> dict:
    mat = m.matrices()
    um = m.undamped_modes()
    return {
        "name": m.name,
        "total_mass_kg": m.total_mass,
        "center_of_mass_m": m.center_of_mass.tolist(),
        "supports": m.support_names,
        "probes_m": {k: v.tolist() for k, v in m.probes.items()},
        "speed_range_rpm": list(m.speed_range_rpm),
        "paper_projection": m.uses_paper_projection,
        "natural_frequencies_hz": um.frequencies_hz.tolist(),
        "rigid_body_modes": um.rigid_body.tolist(),
        "matrices_si": {"M": mat.M.tolist(), "D": mat.D.tolist(), "A": mat.A.tolist()},
    }


def cmd_check(args) -> int:
    m = _machine(args.file)
    s = _check_summary(m)
    if args.json:
        print(json.dumps(s, indent=2))
        return 0
    print(f"{m.name}: valid")
    print(f"  total mass        {m.total_mass:.2f} kg")
    c = m.center_of_mass * 1e3
    print(f"  centre of mass    ({c[0]:.1f}, {c[1]:.1f}, {c[2]:.1f}) mm from the tub's centre of mass")
    print(f"  supports          {', '.join(m.support_names)}")
    for k, p in m.probes.items():
        print(f"  probe             {k}: ({p[0] * 1e3:.0f}, {p[1] * 1e3:.0f}, {p[2] * 1e3:.0f}) mm")
    lo, hi = m.speed_range_rpm
    print(f"  speed range       {lo:.0f}–{hi:.0f} rpm")
    if m.uses_paper_projection:
        print("  note: some elements use the paper's projections (projection = \"paper\")")
    return 0


def cmd_demo(args) -> int:
    m = _machine(None)
    s = _check_summary(m)
    if args.json:
        print(json.dumps(s, indent=2))
        return 0
    mat = m.matrices()
    um = m.undamped_modes()
    print(f"tubdrum demo — {m.name}")
    print(f"  total mass {m.total_mass:.1f} kg, {len(m.support_names)} supports, speed range "
          f"{m.speed_range_rpm[0]:.0f}–{m.speed_range_rpm[1]:.0f} rpm\n")
    print("System matrices (SI: kg, kg m, kg m^2; N/m, N, N m; N s/m, ...), q = [x, y, z, α, β, γ]")
    print(_fmt_matrix(mat.M, "M"))
    print(_fmt_matrix(mat.A, "A"))
    print(_fmt_matrix(mat.D, "D"))
    print("\nUndamped natural frequencies (A φ = λ M φ):")
    print(um.table())
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="tubdrum",
        description="Vibration of horizontal-axis drum machines: modes, critical speeds, unbalance response, run-ups, layout audit.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"tubdrum {__import__('tubdrum').__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", action="store_true", help="machine-readable output (units in the keys)")
    common.add_argument("--quiet", "-q", action="store_true", help="no progress bars")

    d = sub.add_parser("demo", parents=[common], help="the reference machine: summary and report",
                       epilog=EPILOG_DEMO, formatter_class=argparse.RawDescriptionHelpFormatter)
    d.set_defaults(func=cmd_demo)
    c = sub.add_parser("check", parents=[common], help="validate a scenario and echo derived quantities",
                       epilog=EPILOG_CHECK, formatter_class=argparse.RawDescriptionHelpFormatter)
    c.add_argument("file", help="scenario TOML file (or 'reference')")
    c.set_defaults(func=cmd_check)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:
        return int(e.code) if isinstance(e.code, int) else 2
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (errors.ScenarioError, errors.ArgumentError) as e:
        print(f"tubdrum: error: {e}", file=sys.stderr)
        return 2
    except errors.TubdrumError as e:
        print(f"tubdrum: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("tubdrum: interrupted", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
