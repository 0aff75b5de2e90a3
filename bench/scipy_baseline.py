#!/usr/bin/python3
"""scipy baseline of the core benchmark: the paper's Figure 4 stick-slip case with
scipy.integrate.solve_ivp, the tool a researcher would otherwise reach for.

State y = (x, l, v, z):
  x' = v,  l' = vp - v,  m v' = k l - F + u,  z' = v - sigma0 |v| z / g(v),
  F = sigma0 z + sigma1 z' + sigma2 v,  g(v) = Fc + (Fs - Fc) exp(-|v/vs|^alpha).

The right-hand side and its analytic Jacobian are written the idiomatic fast way (scalar math
on the four components, numpy arrays out). The same three root functions as the project
(v, v - vth, v + vth with vth = vs/2) are passed as non-terminal events, so that the solver
locates the same stick/slip events; --no-events leaves them out.

Prints one JSON object on stdout: CPU time of the solve_ivp call alone (time.process_time),
the work (steps, nfev, njev, nlu), the final state, the state (t, x, v) every --sample-every
seconds and the slip times (|v| rising above vth after a stick).

Run with Debian's /usr/bin/python3 (the interpreter that has python3-scipy).
"""
import argparse
import json
import math
import sys
import time

import numpy as np
import scipy
from scipy.integrate import LSODA, Radau, BDF, solve_ivp

# the paper's Figure 4 case (preset "paper-fig4")
FIG4 = dict(m=1.0, k=2.0, vp=2.0, u=0.0, sigma0=2900.0, sigma1=107.0, sigma2=0.0,
            Fc=2.94, Fs=5.88, vs=0.1, alpha=1.0)


def make_model(p):
    m, k, vp, u = p["m"], p["k"], p["vp"], p["u"]
    s0, s1, s2 = p["sigma0"], p["sigma1"], p["sigma2"]
    Fc, Fs, vs, alpha = p["Fc"], p["Fs"], p["vs"], p["alpha"]
    dF = Fs - Fc
    vth = vs / 2.0
    exp, fabs = math.exp, math.fabs

    def rhs(t, y):
        _, l, v, z = y.tolist()
        g = Fc + dF * exp(-fabs(v / vs) ** alpha)
        h = s0 * fabs(v) / g
        zdot = v - h * z
        F = s0 * z + s1 * zdot + s2 * v
        return np.array([v, vp - v, (k * l - F + u) / m, zdot])

    def jac(t, y):
        _, _, v, z = y.tolist()
        sg = 1.0 if v > 0 else -1.0 if v < 0 else 0.0
        r = fabs(v / vs) ** alpha
        e = exp(-r)
        g = Fc + dF * e
        absv_dg = -dF * e * alpha * r * sg
        h = s0 * fabs(v) / g
        dh_dv = s0 * (sg * g - absv_dg) / (g * g)
        dzdot_dv = 1.0 - z * dh_dv
        dzdot_dz = -h
        dF_dv = s1 * dzdot_dv + s2
        dF_dz = s0 + s1 * dzdot_dz
        return np.array([[0.0, 0.0, 1.0, 0.0],
                         [0.0, 0.0, -1.0, 0.0],
                         [0.0, k / m, -dF_dv / m, -dF_dz / m],
                         [0.0, 0.0, dzdot_dv, dzdot_dz]])

    def ev_v(t, y):
        return y[2]

    def ev_vplus(t, y):
        return y[2] - vth

    def ev_vminus(t, y):
        return y[2] + vth

    return rhs, jac, [ev_v, ev_vplus, ev_vminus], vth


def counting(cls):
    """The solver class with a count of accepted steps (one extra Python call per step)."""
    class Counting(cls):
        accepted = [0]  # shared: solve_ivp makes the instance, the caller reads the class

        def _step_impl(self):
            ok, msg = super()._step_impl()
            if ok:
                self.accepted[0] += 1
            return ok, msg
    Counting.__name__ = cls.__name__
    return Counting


def slip_times(sol, rhs, vth, v0):
    """Slip events as the project defines them: |v| rises above vth while sticking."""
    evs = []
    for idx in (1, 2):
        for t, y in zip(sol.t_events[idx], sol.y_events[idx]):
            # direction of the crossing: sign of v' at the event
            a = rhs(t, y)[2]
            rising = a > 0
            evs.append((t, idx, rising))
    evs.sort()
    sticking = abs(v0) < vth
    out = []
    for t, idx, rising in evs:
        rising_abs = (idx == 1) == rising
        if rising_abs == (not sticking):
            continue
        sticking = not rising_abs
        if rising_abs:
            out.append(float(t))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--method", default="LSODA", choices=["LSODA", "Radau", "BDF"])
    ap.add_argument("--rtol", type=float, default=1e-6)
    ap.add_argument("--atol", type=float, default=1e-10)
    ap.add_argument("--t-end", type=float, default=100.0, help="simulated span [s]")
    ap.add_argument("--sample-every", type=float, default=1.0, help="sample interval [s]")
    ap.add_argument("--no-events", action="store_true", help="do not locate stick/slip events")
    a = ap.parse_args(argv)

    p = FIG4
    rhs, jac, events, vth = make_model(p)
    y0 = np.zeros(4)
    n = int(math.floor(a.t_end / a.sample_every + 1e-9))
    t_eval = np.arange(n + 1) * a.sample_every
    if t_eval[-1] < a.t_end:
        t_eval = np.append(t_eval, a.t_end)
    cls = counting({"LSODA": LSODA, "Radau": Radau, "BDF": BDF}[a.method])
    for e in events:
        e.terminal = False
        e.direction = 0

    c0, w0 = time.process_time(), time.perf_counter()
    sol = solve_ivp(rhs, (0.0, a.t_end), y0, method=cls, t_eval=t_eval, rtol=a.rtol,
                    atol=a.atol, jac=jac, events=None if a.no_events else events)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0

    slips = [] if a.no_events else slip_times(sol, rhs, vth, y0[2])
    out = {
        "contestant": "scipy_" + a.method.lower(),
        "method": a.method,
        "scipy": scipy.__version__,
        "numpy": np.__version__,
        "python": sys.version.split()[0],
        "rtol": a.rtol,
        "atol": a.atol,
        "t_end": a.t_end,
        "events": not a.no_events,
        "status": int(sol.status),
        "message": sol.message,
        "cpu_s": cpu,
        "wall_s": wall,
        "steps": int(cls.accepted[0]),
        "nfev": int(sol.nfev),
        "njev": int(sol.njev),
        "nlu": int(sol.nlu),
        "final": [float(c) for c in sol.y[:, -1]],
        "sample_t": [float(t) for t in sol.t],
        "sample_x": [float(c) for c in sol.y[0]],
        "sample_v": [float(c) for c in sol.y[2]],
        "slip_t": slips,
    }
    print(json.dumps(out))
    return 0 if sol.status == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
