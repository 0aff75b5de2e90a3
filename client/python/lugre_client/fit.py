"""Fit jobs of lugred (docs/fit.md, "In the daemon"): the pieces ``Client.fit`` is made of.

``fit_request`` builds a lugre.v1 Fit from columns and names; ``result_dict`` turns a
FitResult into the object ``lugre fit --json`` prints (parameters with value, stderr, start,
determined, bound and partner; rms, noise, cost, converged, reason, iterations, evaluations,
seconds, correlation).
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

from ._pb import pb

COLUMNS = ("t", "x", "v", "l", "F", "z", "vp", "u")  # the trace's columns, as in the CSV


def fit_request(columns: Mapping[str, Sequence[float]], free: Iterable[str] | str, *,
                preset: str = "", params: list[pb.Param] | None = None,
                bounds: Mapping[str, tuple[float, float]] | None = None,
                weights: Mapping[str, float] | None = None, starts: int = 0, stages: int = 0,
                max_iterations: int = 0, max_seconds: float = 0.0) -> pb.Fit:
    """A Fit request: ``columns`` maps t and the measured x, v, l, F, z (and the inputs vp,
    u) to equally long sequences; ``free`` names the parameters to estimate (a list, or
    "a,b"); ``bounds`` maps a free parameter to (lo, hi); ``weights`` a column to its weight.
    The daemon checks everything (INVALID_ARGUMENT with the field)."""
    names = free.split(",") if isinstance(free, str) else list(free)
    body = pb.Fit(preset=preset, params=params or [], free=names, starts=starts,
                  stages=stages, max_iterations=max_iterations, max_seconds=max_seconds)
    for name, values in columns.items():
        body.columns.add(name=name, values=[float(v) for v in values])
    for name, (lo, hi) in (bounds or {}).items():
        body.bounds.add(name=name, lo=float(lo), hi=float(hi))
    for col, w in (weights or {}).items():
        body.weights.add(column=col, weight=float(w))
    return body


def _num(x: float) -> float | None:
    return None if math.isnan(x) or math.isinf(x) else x


def result_dict(r: pb.FitResult) -> dict:
    """A FitResult as the object of ``lugre fit --json``."""
    n = len(r.parameters)
    params = {}
    for p in r.parameters:
        params[p.name] = {
            "value": p.value,
            "stderr": _num(p.std_error) if p.determined else None,
            "start": p.start,
            "determined": p.determined,
            "bound": "lo" if p.bound < 0 else "hi" if p.bound > 0 else None,
            "partner": p.partner or None,
        }
    corr = list(r.correlation)
    return {
        "parameters": params,
        "rms": {c.name: c.rms for c in r.columns if not math.isnan(c.rms)},
        "noise": {c.name: c.noise for c in r.columns if not math.isnan(c.noise)},
        "cost": r.cost,
        "converged": r.converged,
        "reason": r.reason,
        "iterations": r.iterations,
        "evaluations": r.evaluations,
        "seconds": r.seconds,
        "correlation": [corr[i * n:(i + 1) * n] for i in range(n)] if len(corr) == n * n else [],
    }
