#!/usr/bin/env python3
"""Dwell controller: drives the capsule to each station and holds it at rest there.

A closed loop over lugred in lockstep: each control cycle is one Step request that applies the
pulling velocity vp decided from the state the previous Step returned. The law is a cascade:

    v_des = sat(Kx (x_t - x), vmax)                     position -> velocity
    F_des = Fss(v_des) + m Kv (v_des - v)               velocity -> spring force
    vp    = sat(v + Kl (F_des / k - l), vp_max)         force -> pulling velocity (l' = vp - v)

where Fss is the model's steady-state friction g(v) sgn(v) + sigma2 v (``--feedforward
coulomb`` uses Fc sgn(v) instead, which sticks short of the target: there the demanded force
Fc + m Kv Kx e stays below the stiction force Fs). Once the capsule is within ``--tol`` of the
target with |v| < ``--rest-v`` the spring is relaxed (vp = -Kl l) and friction holds the capsule;
after ``dwell`` seconds at rest it goes on to the next station. The dwell counts from arrival:
``--max-travel`` bounds only the time to get there (each time the capsule sets off towards the
station), so a dwell of any length can be held.

Usage: dwell_controller.py [--server EP] [--station X[:DWELL]]... [--stations X:T,...] [--json]
                           [--csv FILE] [--server-key FILE|Z85 --key NAME]
       (--server defaults to $LUGRE_SERVER, then tcp://127.0.0.1:5555; a negative station:
       --station=-0.5:2; --help lists the gains and limits; CURVE keys as for the C tools:
       --server-key/--key, or LUGRE_SERVER_KEY/LUGRE_KEY)
Exit status: 0 every station reached and held, 1 not, 2 usage or a bad key, 3 no server, a
server error or no lugre_client / generated lugre_pb2 on PYTHONPATH.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import statistics
import sys
import time
from dataclasses import asdict, dataclass, field
from typing import TextIO

try:
    from lugre_client import (DEFAULT_ENDPOINT, CertificateError, Client, CurveKeys, LugreError,
                              LugreGone, LugreRefused, LugreTimeout, default_endpoint, pb)
except ImportError as _e:  # no PYTHONPATH to the package or to the generated module
    print(f"dwell_controller: {_e}", file=sys.stderr)
    sys.exit(3)


@dataclass
class Station:
    """A target and what happened there."""

    target: float                 # [m]
    dwell: float                  # [s] to hold at rest
    reached: bool = False         # held at rest for the whole dwell
    error: float = math.nan       # x_t - x at the end [m]
    travel_time: float = math.nan  # [s] from the start of the move to the first rest there
    hold_time: float = math.nan   # [s] from that arrival to the end of the dwell
    time_at_rest: float = 0.0     # [s] at rest within tolerance while holding
    max_error_at_rest: float = 0.0  # [m] largest |x_t - x| while at rest
    max_speed_at_rest: float = 0.0  # [m/s] largest |v| while holding


@dataclass
class Gains:
    """Controller gains and limits."""

    kx: float = 2.0      # [1/s] position loop
    kv: float = 40.0     # [1/s] velocity loop (must beat the Stribeck slope (Fs - Fc) / (m vs))
    kl: float = 0.0      # [1/s] elongation loop; 0: 1/dt (deadbeat)
    vmax: float = 0.5    # [m/s] largest commanded capsule speed
    vp_max: float = 20.0  # [m/s] largest pulling velocity
    tol: float = 0.005   # [m] "at the target"
    rest_v: float = 1e-3  # [m/s] "at rest"
    feedforward: str = "stribeck"


@dataclass
class Model:
    """The parameters the law needs, read from the session (GetReply.params)."""

    m: float
    k: float
    fc: float
    fs: float
    vs: float
    alpha: float
    sigma2: float
    law: str

    @classmethod
    def from_params(cls, params: list[pb.Param]) -> "Model":
        p = {q.name: q for q in params}
        return cls(p["m"].value, p["k"].value, p["Fc"].value, p["Fs"].value, p["vs"].value,
                   p["alpha"].value, p["sigma2"].value, p["law"].text)

    def fss(self, v: float) -> float:
        """Steady-state friction at velocity v (the law's g(v) sgn(v) + sigma2 v)."""
        if v == 0.0:
            return 0.0
        g = self.fc if self.law == "dahl" else \
            self.fc + (self.fs - self.fc) * math.exp(-abs(v / self.vs) ** self.alpha)
        return math.copysign(g, v) + self.sigma2 * v


@dataclass
class Summary:
    """What the run did (printed, or as JSON with --json)."""

    server: str
    session: int
    preset: str
    dt: float
    steps: int = 0
    sim_time: float = 0.0
    ok: bool = False
    stations: list[Station] = field(default_factory=list)
    cycle_ms_median: float = math.nan  # controller's own time per cycle (decide + Step round trip)
    cycle_ms_p99: float = math.nan
    retries: int = 0


def sat(x: float, limit: float) -> float:
    """x clipped to [-limit, limit]."""
    return max(-limit, min(limit, x))


class DwellController:
    """Runs the stations on one lockstep session."""

    def __init__(self, client: Client, session: pb.SessionInfo, model: Model, gains: Gains,
                 trace: TextIO | None = None) -> None:
        self.c = client
        self.sid = session.id
        self.dt = session.dt
        self.model = model
        self.g = gains
        self.kl = gains.kl or 1.0 / self.dt
        self.step = session.step_index
        self.cycle_s: list[float] = []
        self.writer = csv.writer(trace, lineterminator="\n") if trace else None
        if self.writer:  # the columns of the C tools' trace CSV (lugre plot reads it), then ours
            self.writer.writerow(["t", "x", "v", "z", "l", "F", "vp", "u", "station", "holding"])

    def vp_move(self, target: float, x: float, v: float, l: float) -> float:
        """The cascade: position error -> desired velocity -> spring force -> pulling velocity."""
        m, g = self.model, self.g
        v_des = sat(g.kx * (target - x), g.vmax)
        if g.feedforward == "coulomb":
            f_ff = math.copysign(m.fc, v_des) if v_des else 0.0
        else:
            f_ff = m.fss(v_des)
        f_des = f_ff + m.m * g.kv * (v_des - v)
        return sat(v + self.kl * (f_des / m.k - l), g.vp_max)

    def run_station(self, st: Station, index: int, state: pb.State,
                    max_travel: float) -> pb.State:
        """Moves to st.target and holds there for st.dwell; returns the last state.

        ``max_travel`` bounds the time spent moving towards the target since setting off (or
        since being pushed off while holding); the dwell counts from arrival and is not in it.
        """
        x, v, l = state.x, state.v, state.l
        t0 = self.step * self.dt
        moving_since = t0       # the departure the travel allowance counts from
        arrived = math.nan      # the latest arrival, where the dwell counts from
        holding = False
        while True:
            t = self.step * self.dt
            err = st.target - x
            if not holding and abs(err) < self.g.tol and abs(v) < self.g.rest_v:
                holding = True
                arrived = t
                if math.isnan(st.travel_time):
                    st.travel_time = t - t0
            elif holding and abs(err) > 2 * self.g.tol:
                holding = False  # pushed off: go back to moving, with a new allowance
                moving_since = t
                st.time_at_rest = 0.0
            if holding and st.time_at_rest >= st.dwell - 1e-9:
                st.reached = True
                st.hold_time = t - arrived
                break
            if not holding and t - moving_since > max_travel:
                break
            tc = time.perf_counter()
            vp = sat(-self.kl * l, self.g.vp_max) if holding else self.vp_move(st.target, x, v, l)
            r = self.c.step(self.sid, self.step, 1, vp=vp)
            self.cycle_s.append(time.perf_counter() - tc)
            self.step = r.step_index
            x, v, l = r.state.x, r.state.v, r.state.l
            if holding:
                st.max_speed_at_rest = max(st.max_speed_at_rest, abs(v))
                if abs(v) < self.g.rest_v and abs(st.target - x) < self.g.tol:
                    st.time_at_rest += self.dt
                    st.max_error_at_rest = max(st.max_error_at_rest, abs(st.target - x))
            state = r.state
            if self.writer:
                cols = (r.t, x, v, state.z, l, r.outputs.friction, r.inputs.vp, r.inputs.u)
                # repr: the shortest text that reads back to the same double
                self.writer.writerow([repr(c) for c in cols] + [index, int(holding)])
        st.error = st.target - x
        return state


def parse_station(text: str, default_dwell: float) -> Station:
    """'X' or 'X:DWELL' as a Station."""
    try:
        pos, _, dwell = text.partition(":")
        st = Station(float(pos), float(dwell) if dwell else default_dwell)
    except ValueError:
        raise argparse.ArgumentTypeError(f"station {text!r}: expected X or X:DWELL (numbers)")
    if not math.isfinite(st.target) or not st.dwell >= 0 or not math.isfinite(st.dwell):
        raise argparse.ArgumentTypeError(f"station {text!r}: needs a finite X and DWELL >= 0")
    return st


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(
        description="Drive the LuGre capsule of a lugred session to each station and hold it "
                    "at rest there, by setting the pulling velocity each step (lockstep).")
    ap.add_argument("--server", metavar="EP", default=None,
                    help="lugred request endpoint (default: env LUGRE_SERVER, else "
                         f"{DEFAULT_ENDPOINT})")
    ap.add_argument("--station", action="append", metavar="X[:DWELL]", default=[],
                    help="target position [m] and dwell time [s]; repeat for several, "
                         "write a negative one as --station=-0.5:2 (default 1.0)")
    ap.add_argument("--stations", action="append", metavar="X:T,...", default=[],
                    help="several stations at once, as for lugre-dwell: 1:2,2.5:2,0.5:1 "
                         "(after those of --station)")
    ap.add_argument("--dwell", type=float, default=2.0,
                    help="dwell time of stations that give none [s] (default %(default)s)")
    ap.add_argument("--max-travel", type=float, default=30.0, metavar="S",
                    help="simulated time allowed to reach a station, from setting off to "
                         "arriving at rest; the dwell counts from arrival (default %(default)s)")
    ap.add_argument("--preset", default="paper-fig4", help="session preset (default %(default)s)")
    ap.add_argument("--set", "--param", dest="param", action="append", default=[],
                    metavar="NAME=VALUE",
                    help="parameter override on the preset, as for the C tools; repeatable")
    ap.add_argument("--dt", type=float, default=0.0,
                    help="control period = communication step [s] (default: the server's, 0.01)")
    d = Gains()
    for name, hint in [("kx", "position gain [1/s]"), ("kv", "velocity gain [1/s]"),
                       ("kl", "elongation gain [1/s], 0: 1/dt"), ("vmax", "max speed [m/s]"),
                       ("vp_max", "max pulling velocity [m/s]"), ("tol", "position tolerance [m]"),
                       ("rest_v", "rest threshold on |v| [m/s]")]:
        ap.add_argument("--" + name.replace("_", "-"), dest=name, type=float,
                        default=getattr(d, name), help=f"{hint} (default %(default)s)")
    ap.add_argument("--feedforward", choices=["stribeck", "coulomb"], default=d.feedforward,
                    help="friction feedforward of the velocity loop (default %(default)s)")
    ap.add_argument("--server-key", metavar="FILE|Z85", default="",
                    help="CURVE: the daemon's public certificate or its Z85 key "
                         "(default: env LUGRE_SERVER_KEY)")
    ap.add_argument("--key", metavar="NAME", default="",
                    help="CURVE: this controller's key pair NAME, NAME_secret from `lugre keygen "
                         "NAME` (default: env LUGRE_KEY)")
    ap.add_argument("--timeout", "--timeout-ms", dest="timeout_ms", type=int, default=2000,
                    metavar="MS",
                    help="wait this long for a reply before retrying [ms], as for the C tools "
                         "(default %(default)s)")
    ap.add_argument("--csv", metavar="FILE", help="write the trace the controller saw")
    ap.add_argument("--json", action="store_true", help="print the summary as JSON")
    ap.add_argument("--keep", action="store_true", help="do not destroy the session at the end")
    a = ap.parse_args(argv)
    try:
        listed = [x for group in a.stations for x in group.split(",") if x]
        a.stations = [parse_station(s, a.dwell) for s in (a.station + listed) or ["1.0"]]
    except argparse.ArgumentTypeError as e:
        ap.error(str(e))
    params: dict[str, float | str] = {}
    for item in a.param:
        name, eq, value = item.partition("=")
        if not eq or not name:
            ap.error(f"--param {item!r}: expected NAME=VALUE")
        try:
            params[name] = float(value)
        except ValueError:
            params[name] = value  # text-valued, like law=dahl
    a.params = params
    if a.dt < 0 or not a.max_travel > 0 or a.timeout_ms <= 0:
        ap.error("--dt must be >= 0, --max-travel and --timeout > 0")
    a.server = a.server or default_endpoint()
    return a


def print_summary(s: Summary, out: TextIO) -> None:
    print(f"dwell controller: session {s.session} ({s.preset}, dt {s.dt:g} s) on {s.server}",
          file=out)
    for i, st in enumerate(s.stations):
        state = "held" if st.reached else "NOT held"
        print(f"  station {i}: target {st.target:+.4f} m  {state}  error {st.error:+.2e} m  "
              f"travel {st.travel_time:.2f} s  at rest {st.time_at_rest:.2f} s of {st.dwell:g} s  "
              f"(max |v| {st.max_speed_at_rest:.1e} m/s while holding)", file=out)
    print(f"  {s.steps} steps, {s.sim_time:.2f} s simulated; control cycle median "
          f"{s.cycle_ms_median:.3f} ms, p99 {s.cycle_ms_p99:.3f} ms; {s.retries} retries",
          file=out)
    print("  result: " + ("every station reached and held" if s.ok else "FAILED"), file=out)


def main(argv: list[str] | None = None) -> int:
    a = parse_args(argv)
    gains = Gains(kx=a.kx, kv=a.kv, kl=a.kl, vmax=a.vmax, vp_max=a.vp_max, tol=a.tol,
                  rest_v=a.rest_v, feedforward=a.feedforward)
    try:  # CURVE when the keys are given or in the environment, as for the C tools
        keys = CurveKeys.load(a.server_key, a.key, environ=os.environ)
    except CertificateError as e:
        print(f"dwell_controller: {e}", file=sys.stderr)
        return 2
    try:
        client = Client(a.server, timeout_ms=a.timeout_ms, retries=2, name="dwell_controller.py",
                        curve=keys)
    except ValueError as e:
        print(f"dwell_controller: --server: {e}", file=sys.stderr)
        return 2
    session: pb.SessionInfo | None = None
    trace = open(a.csv, "w", newline="") if a.csv else None
    try:
        client.hello()
        session = client.create(a.preset, a.params, dt=a.dt, label="dwell_controller.py")
        got = client.get(session.id)
        ctl = DwellController(client, session, Model.from_params(list(got.params)), gains, trace)
        summary = Summary(a.server, session.id, session.preset, session.dt)
        state = got.state
        for i, st in enumerate(a.stations):
            state = ctl.run_station(st, i, state, a.max_travel)
            summary.stations.append(st)
            if not st.reached:
                break
        summary.stations += a.stations[len(summary.stations):]
        summary.steps = ctl.step
        summary.sim_time = ctl.step * ctl.dt
        summary.ok = all(st.reached for st in a.stations)
        if ctl.cycle_s:
            ms = sorted(1000 * c for c in ctl.cycle_s)
            summary.cycle_ms_median = statistics.median(ms)
            summary.cycle_ms_p99 = ms[min(len(ms) - 1, int(0.99 * len(ms)))]
        summary.retries = client.counters.retries
    except LugreRefused as e:
        hint = ("does its allowlist (--keys-dir) hold this key, and is --server-key its key?"
                if keys else "give --server-key and --key")
        print(f"dwell_controller: {e}: {hint}", file=sys.stderr)
        return 3
    except LugreGone as e:  # it was there: no hint about starting it
        print(f"dwell_controller: {e}", file=sys.stderr)
        return 3
    except LugreTimeout as e:
        hint = ("is lugred running there, and does its allowlist (--keys-dir) hold this key and "
                "--server-key its key?" if keys else
                "is lugred running there? (build/default/bin/lugred --rpc ENDPOINT; with "
                "CURVE give --server-key and --key)")
        print(f"dwell_controller: {e}: {hint}", file=sys.stderr)
        return 3
    except LugreError as e:
        print(f"dwell_controller: lugred refused a request: {e}", file=sys.stderr)
        return 3
    finally:
        if trace:
            trace.close()
        if session is not None and not a.keep:
            try:
                client.destroy(session.id)
            except (LugreError, LugreTimeout):
                pass
        client.close()
    if a.json:
        print(json.dumps(_nan_to_none(asdict(summary)), indent=2))
    else:
        print_summary(summary, sys.stdout)
    return 0 if summary.ok else 1


def _nan_to_none(o: object) -> object:
    """JSON has no NaN: undefined numbers become null."""
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _nan_to_none(v) for k, v in o.items()}
    if isinstance(o, list):
        return [_nan_to_none(v) for v in o]
    return o


if __name__ == "__main__":
    sys.exit(main())
