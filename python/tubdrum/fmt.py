"""Number formatting for text a person reads (CLI, summaries, the report): one place.

Fixed-point for ordinary magnitudes, engineering-style %g beyond them (so 1e300 is never printed
as a 301-digit integer), "n/a" for NaN, "unbounded" for ±inf (an undamped resonance), and no negative zero ("-0.000" is
"0.000").

Examples
--------
>>> num(12.3456, 2), num(1e300, 0), num(-1e-9, 3), num(float("nan"), 1)
('12.35', '1e+300', '0.000', 'n/a')
>>> mm(0.0152)
'15.20 mm'
"""

from __future__ import annotations

import math

#: Magnitudes from which fixed-point gives way to %g (fixed-point would need this many digits).
LARGE = 1e6


def num(x, decimals: int = 3, *, sig: int = 4) -> str:
    """``x`` with ``decimals`` decimals, or in %g with ``sig`` significant digits when |x| ≥ 1e6;
    "n/a" for NaN, "unbounded" for ±inf; never "-0"."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    if math.isnan(v):
        return "n/a"
    if math.isinf(v):
        return "unbounded"
    if abs(v) >= LARGE:
        return f"{v:.{sig}g}"
    s = f"{v:.{decimals}f}"
    if s.startswith("-") and float(s) == 0.0:
        s = s[1:]
    return s


def mm(x_m, decimals: int = 2) -> str:
    """A length in m shown in mm: ``mm(0.0152) == '15.20 mm'``; "n/a" or "unbounded" (no unit) when
    not finite."""
    try:
        v = float(x_m)
    except (TypeError, ValueError):
        return str(x_m)
    if not math.isfinite(v):
        return num(v)
    return f"{num(v * 1e3, decimals)} mm"


def rpm(x_rpm, decimals: int = 0) -> str:
    """A speed in rpm (already converted), e.g. ``'1200 rpm'``."""
    s = num(x_rpm, decimals)
    return s if s == "n/a" else f"{s} rpm"




def short_repr(obj) -> str:
    """A one-line repr of a results object: scalars and short strings as values, arrays by
    shape and dtype, lists by length (a 101-speed Campbell diagram prints in one line, not 46 kB)."""
    import dataclasses

    import numpy as np

    parts = []
    fields = [f.name for f in dataclasses.fields(obj) if f.repr] if dataclasses.is_dataclass(obj) else list(vars(obj))
    if dataclasses.is_dataclass(obj) and getattr(obj, "__dict__", {}).get("friction") is not None:
        fields.append("friction")  # the friction dampers' state a linear result was computed in
    fields += list(getattr(type(obj), "_repr_properties", ()))  # attributes computed on first read
    for name in fields:
        if name.startswith("_"):
            continue
        v = getattr(obj, name, None)
        if isinstance(v, np.ndarray):
            small = v.ndim == 1 and v.size <= 6 and v.dtype.kind in "biuf"
            s = np.array2string(v, precision=4, separator=", ", max_line_width=10**6) if small else f"array{v.shape} {v.dtype}"
        elif isinstance(v, (list, tuple, dict)) and len(v) > 6:
            s = f"{type(v).__name__} of {len(v)}"
        elif isinstance(v, float):
            s = num(v, 4) if abs(v) >= 1e-3 or v == 0 else f"{v:.4g}"
        elif isinstance(v, (str, int, bool, type(None))) or (isinstance(v, (list, tuple)) and len(repr(v)) <= 80):
            s = repr(v) if not isinstance(v, str) or len(v) <= 60 else repr(v[:57] + "...")
        elif isinstance(v, (list, tuple, dict)):
            s = f"{type(v).__name__} of {len(v)}"
        elif isinstance(v, complex):
            s = f"{v:.4g}"
        else:
            s = f"<{type(v).__name__}>"
        parts.append(f"{name}={s}")
    return f"{type(obj).__name__}({', '.join(parts)})"


__all__ = ["num", "mm", "rpm", "short_repr", "LARGE"]
