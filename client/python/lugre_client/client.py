"""A REQ client of lugred: one frame out (a Request), one frame back (a Reply).

Retries the Lazy Pirate way: when no reply comes within ``timeout_ms`` the REQ socket is closed
and reopened and the *same* request (same bytes, same ``request_id``) is sent again, up to
``retries`` times. The request is serialized once and the same bytes go out on every attempt.
Every request carries the client's ``client_id`` (64 random bits drawn once per Client, never
0): a lugred of lugre.v1.1 answers a retried state-changing request (Create, Destroy, Step,
SetInputs, ...) with the reply of its first attempt, so it is applied at most once. With
``expected_step`` a retried Step can never apply twice on any daemon.

With ``server_key`` and ``key`` (or ``curve``, a ``CurveKeys``) the socket is a CurveZMQ
client; the keys are set again on every socket a retry opens.

Used as a context manager (``with Client(...) as c:``) a Client destroys, when the block ends
however it ends, the sessions it created (``create``, ``restore`` into a new session) and did
not destroy or hand over (``keep``, or ``create(..., keep=True)``). A Client not used as a
context manager leaves its sessions on the daemon, as ``close`` always does.

Without an endpoint a Client connects to ``$LUGRE_SERVER``, else to tcp://127.0.0.1:5555.
"""
from __future__ import annotations

import os
import secrets
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Optional

import zmq
from google.protobuf.message import DecodeError

from ._pb import pb
from .curve import Certificate, CurveKeys, PathArg, apply, resolve
from .link import (AUTH_REFUSED, DEAD_AFTER_MS, MECHANISM_MISMATCH, STOPPED_ANSWERING, Link,
                   heartbeats)
from .fit import fit_request, result_dict

DEFAULT_ENDPOINT = "tcp://127.0.0.1:5555"
SERVER_ENV = "LUGRE_SERVER"  # the request endpoint when none is given, as for the C tools
PROTOCOL_MAJOR = pb.PROTOCOL_MAJOR  # the .proto's Protocol enum: written once
PROTOCOL_MINOR = pb.PROTOCOL_MINOR

ParamValue = float | int | str


class LugreError(Exception):
    """The daemon refused a request: the lugre.v1 Error of its Reply.

    Attributes: ``code`` (a ``lugre.v1.ErrorCode`` number), ``code_name`` ("NOT_FOUND", ...),
    ``message`` (one line, for people), ``field`` (the offending field or ""),
    ``current_step`` (the session's step index on a refused Step) and ``request`` (the body
    case of the request, "step", "create", ...).
    """

    def __init__(self, code: int, message: str, field: str = "", current_step: int = 0,
                 request: str = "") -> None:
        self.code = code
        try:
            self.code_name = pb.ErrorCode.Name(code)
        except ValueError:
            self.code_name = f"ERROR_{code}"
        self.message = message
        self.field = field
        self.current_step = current_step
        self.request = request
        where = f" [{field}]" if field else ""
        super().__init__(f"{request or 'request'}: {self.code_name}{where}: {message}")

    @classmethod
    def from_wire(cls, err: pb.Error, request: str = "") -> "LugreError":
        """Builds the exception from a Reply's Error."""
        return cls(err.code, err.message, err.field, err.current_step, request)


class LugreTimeout(TimeoutError):
    """No reply came after every attempt (the daemon is down, unreachable or overloaded)."""


class LugreGone(LugreTimeout):
    """The daemon stopped answering: the connection was up and has been down for
    ``DEAD_AFTER_MS`` (killed, frozen or cut off). Its text has the words every lugre program
    uses, "lugred at EP stopped answering"; a LugreTimeout, so code that catches those
    catches this too."""


class LugreProtocolError(RuntimeError):
    """A reply that does not decode, has the wrong shape, or answers another request."""


class LugreRefused(LugreTimeout):
    """No reply can come: the daemon refused the connection's handshake. It wants CURVE keys
    this client does not have (or the other way round), or it does not accept this client's
    key. A LugreTimeout, as a refusal was before the client could tell."""


_LOST, _DEAD, _REFUSED = object(), object(), object()  # what _wait saw besides a reply
_DEAD_GRACE_S = 0.5  # a new socket gives a daemon that came back this long to answer


@dataclass
class Counters:
    """What a Client did, for tests and diagnostics."""

    requests: int = 0   # calls that sent a request
    attempts: int = 0   # sends, retries included
    retries: int = 0    # resends after a timeout
    timeouts: int = 0   # calls that gave up


def make_params(params: Mapping[str, ParamValue] | None) -> list[pb.Param]:
    """(name, value) pairs as lugre.v1 Params: numbers go in ``value``, strings in ``text``."""
    out: list[pb.Param] = []
    for name, value in (params or {}).items():
        if isinstance(value, str):
            out.append(pb.Param(name=name, text=value))
        else:
            out.append(pb.Param(name=name, value=float(value)))
    return out


@dataclass(frozen=True)
class Linearization:
    """A LinearizeReply, shaped for reading: J as 4 rows in state order (x, l, v, z)."""

    jacobian: tuple[tuple[float, ...], ...]
    eigenvalues: tuple[complex, ...]              # sorted by real part, descending
    characteristic_polynomial: tuple[float, ...]  # det(sI - J) of the (l, v, z) block at the
    #                                               origin, highest power first
    critical_damping: float                       # 2 sqrt(k m)
    state: pb.State                               # where J was evaluated

    @classmethod
    def from_reply(cls, r: pb.LinearizeReply) -> "Linearization":
        j = tuple(r.jacobian)
        n = int(round(len(j) ** 0.5))
        return cls(tuple(j[i * n:(i + 1) * n] for i in range(n)),
                   tuple(complex(e.re, e.im) for e in r.eigenvalues),
                   tuple(r.characteristic_polynomial), r.critical_damping, r.state)


def default_endpoint(environ: Mapping[str, str] | None = None) -> str:
    """``$LUGRE_SERVER`` when set and not empty, else tcp://127.0.0.1:5555."""
    env = os.environ if environ is None else environ
    return env.get(SERVER_ENV) or DEFAULT_ENDPOINT


def connectable(bound: str, via: str) -> str:
    """``bound`` (an endpoint a daemon bound) with a wildcard host replaced by the host of
    ``via`` (the endpoint a client reaches the daemon at), as the C controllers do."""
    scheme, sep, rest = bound.partition("://")
    vscheme, vsep, vrest = via.partition("://")
    host, colon, port = rest.rpartition(":")
    if not sep or not vsep or not colon or host not in ("*", "0.0.0.0", "[::]"):
        return bound
    vhost = vrest.rpartition(":")[0] or vrest
    return f"{scheme}://{vhost}:{port}"


class Client:
    """One REQ connection to a daemon's request endpoint. Not thread-safe: one per thread.

    >>> with Client("tcp://127.0.0.1:5555") as c:
    ...     info = c.create("paper-fig4")
    ...     r = c.step(info.id, expected_step=0, count=100, vp=2.0)
    ...     kept = c.create("paper-fig4", keep=True).id   # outlives the block
    >>> # the block's end destroyed info.id, not kept
    """

    def __init__(self, endpoint: str | None = None, *, timeout_ms: int = 5000,
                 retries: int = 3, first_timeout_ms: int = 0, first_retries: int = 0,
                 name: str = "lugre_client.py",
                 context: zmq.Context | None = None,
                 server_key: PathArg | Certificate | None = None,
                 key: PathArg | Certificate | tuple[str, str] | None = None,
                 curve: CurveKeys | None = None) -> None:
        """``endpoint``: the daemon's request endpoint; None or "": ``$LUGRE_SERVER``, else
        tcp://127.0.0.1:5555. ``timeout_ms``: the wait for one reply; ``retries``: resends
        after a timeout (the same bytes, so applied once). ``first_timeout_ms`` and
        ``first_retries`` (0: as the others) cap the first call only, as the C library's
        options of the same names: nothing answering is said within a few seconds, while
        later calls keep the patience asked for.

        ``server_key``: the daemon's public certificate file or its Z85 key; ``key``: this
        client's pair, ``NAME`` as written by ``lugre keygen NAME`` (reads ``NAME_secret``) or
        a ``(public, secret)`` pair of Z85 keys; or ``curve``, keys already loaded (for
        instance ``CurveKeys.load(a, b, environ=os.environ)``). Both or neither: a bad or
        missing key raises CertificateError (a ValueError) here, before anything is sent."""
        if timeout_ms <= 0 or retries < 0:
            raise ValueError("timeout_ms must be > 0 and retries >= 0")
        if first_timeout_ms < 0 or first_retries < 0:
            raise ValueError("first_timeout_ms and first_retries must be >= 0 (0: as the others)")
        self._curve = resolve(curve, server_key, key)
        self.endpoint = endpoint or default_endpoint()
        self.timeout_ms = timeout_ms
        self.retries = retries
        self._first = (first_timeout_ms, first_retries)
        self.name = name
        self.counters = Counters()
        self._ctx = context or zmq.Context.instance()
        self._sock: zmq.Socket | None = None
        self._link = Link()  # is the daemon there (link.py)
        self._opened = 0.0  # when the socket was opened: it has tried to connect since
        # Ids are unique per client; a random start keeps a restarted client from matching
        # the reply a session cached for its predecessor.
        self._next_id = secrets.randbits(48) + 1
        # Drawn once per client: with (client_id, request_id) the daemon knows a retry.
        client_id = 0
        while client_id == 0:
            client_id = secrets.randbits(64)
        self._client_id = client_id
        self._owned: dict[int, None] = {}  # sessions made here, in order (an ordered set)
        self._managing = False  # inside ``with``: the block's end destroys what is owned
        self._open()

    @property
    def client_id(self) -> int:
        """The random 64-bit id (never 0) this client sends in every request."""
        return self._client_id

    @property
    def curve(self) -> CurveKeys | None:
        """The CURVE keys of the connection (None: plaintext)."""
        return self._curve

    # ---- connection ------------------------------------------------------------------------

    def _open(self) -> None:
        if self._sock is not None:
            self._link.detach(self._sock)
            self._sock.close(linger=0)
        s = self._ctx.socket(zmq.REQ)
        s.setsockopt(zmq.LINGER, 0)
        s.setsockopt(zmq.RECONNECT_IVL, 100)
        s.setsockopt(zmq.RECONNECT_IVL_MAX, 1000)
        s.setsockopt(zmq.CONNECT_TIMEOUT, self.timeout_ms)
        heartbeats(s)
        apply(s, self._curve)  # on every socket, the ones a retry opens too
        try:
            self._link.attach(self._ctx, s)
            s.connect(self.endpoint)
        except zmq.ZMQError as e:
            self._link.detach(s)
            s.close(linger=0)
            raise ValueError(f"cannot connect to {self.endpoint!r}: {e}") from e
        self._sock = s
        self._opened = time.monotonic()

    def close(self) -> None:
        """Closes the socket (the shared ZeroMQ context stays)."""
        if self._sock is not None:
            self._link.detach(self._sock)
            self._sock.close(linger=0)
            self._sock = None

    def down_ms(self) -> int:
        """How long the connection to the daemon has been down (ms): 0 while it is up or
        before it was ever up."""
        return self._link.down_ms()

    def __enter__(self) -> "Client":
        self._managing = True
        return self

    def __exit__(self, *exc: object) -> None:
        try:
            if self._managing:
                self._destroy_owned()
        finally:
            self._managing = False
            self.close()

    # ---- the sessions this client made -----------------------------------------------------

    @property
    def owned(self) -> tuple[int, ...]:
        """The sessions this client created and has neither destroyed nor handed over with
        ``keep``, oldest first: the ones the end of a ``with Client(...)`` block destroys."""
        return tuple(self._owned)

    def keep(self, session_id: int) -> int:
        """Hands a session over: the end of the ``with`` block leaves it on the daemon.
        Returns ``session_id``. A session this client did not create is left alone anyway."""
        self._owned.pop(session_id, None)
        return session_id

    def _own(self, info: pb.SessionInfo, keep: bool) -> pb.SessionInfo:
        if not keep:
            self._owned[info.id] = None
        return info

    def _destroy_owned(self) -> None:
        """Destroys the owned sessions, newest first. A daemon that stopped answering (or
        one Destroy that times out) is not asked further: nothing is left there to clean up,
        or it cannot be told; a session already gone (NOT_FOUND) is not an error. Never
        raises a LugreError or LugreTimeout, so the block's own exception stays the one."""
        while self._owned and self._sock is not None and self.down_ms() == 0:
            sid = next(reversed(self._owned))
            try:
                self.destroy(sid)
            except (LugreError, LugreProtocolError):
                pass  # gone already, not this client's to destroy any more, or a bad reply
            except LugreTimeout:
                break  # the daemon does not answer: asking about the others would not help
            finally:
                self._owned.pop(sid, None)

    # ---- one request -----------------------------------------------------------------------

    def _limits(self) -> tuple[int, int]:
        """(timeout_ms, retries) of the call being made: the first one's caps, if any."""
        if self.counters.requests:  # not the first call
            return self.timeout_ms, self.retries
        ft, fr = self._first
        return (min(ft, self.timeout_ms) if ft else self.timeout_ms,
                min(fr, self.retries) if fr else self.retries)

    def _wait(self, request_id: int, timeout_ms: int):
        """The reply to request_id, or None when none came within timeout_ms; _LOST when the
        connection dropped under the request, _DEAD when it has been down too long, _REFUSED
        when the daemon refused the handshake."""
        assert self._sock is not None
        deadline = time.monotonic() + timeout_ms / 1000
        link = self._link
        while True:
            was_up = link.up
            down = link.down_ms()
            if link.handshake_error:
                return _REFUSED
            if was_up and not link.up:
                return _LOST
            if down >= DEAD_AFTER_MS and time.monotonic() - self._opened >= _DEAD_GRACE_S:
                return _DEAD
            left_ms = max(0, int((deadline - time.monotonic()) * 1000))
            if down:
                left_ms = min(left_ms, 100)  # judge the absence again soon
            poller = zmq.Poller()
            poller.register(self._sock, zmq.POLLIN)
            if link.mon is not None:
                poller.register(link.mon, zmq.POLLIN)
            ready = dict(poller.poll(left_ms))
            if self._sock not in ready:
                if time.monotonic() < deadline:
                    continue  # a monitor event, or a look at the absence
                return None
            frames = self._sock.recv_multipart()
            try:
                if len(frames) != 1:
                    raise DecodeError(f"{len(frames)} frames")
                reply = pb.Reply.FromString(frames[0])
            except DecodeError as e:
                self._open()  # the REQ socket is out of step with its peer
                raise LugreProtocolError(f"reply from {self.endpoint} does not decode: {e}") from e
            if reply.request_id == request_id:
                return reply
            # A REQ socket never sees a stale reply; a peer that sends one is confused.
            # Treat it as lost: the retry resends the same id.
            return None

    def _refused(self, case: str) -> None:
        e, self._link.handshake_error = self._link.handshake_error, 0
        self._open()
        where = f"{case or 'request'}: lugred at {self.endpoint}"
        if e == AUTH_REFUSED:
            raise LugreRefused(f"{where} refused this client's CURVE key")
        if e == MECHANISM_MISMATCH and self._curve is not None:
            raise LugreRefused(f"{where} does not use CURVE: connect without keys")
        if e == MECHANISM_MISMATCH:
            raise LugreRefused(f"{where} wants CURVE keys (server_key= and key=, or "
                               "LUGRE_SERVER_KEY and LUGRE_KEY)")
        raise LugreRefused(f"{where}: the ZMTP handshake failed (0x{e:x})")

    def call(self, request: pb.Request) -> pb.Reply:
        """Sends request (its request_id and client_id are set here) and returns the Reply.

        The request is serialized once: every attempt sends the same bytes.

        Raises LugreError when the Reply carries an error, LugreTimeout when no reply came
        after 1 + retries attempts (the first call: within its caps, first_timeout_ms and
        first_retries), LugreProtocolError on a malformed reply.
        """
        if self._sock is None:
            self._open()
        case = request.WhichOneof("body") or ""
        request.request_id = self._next_id
        request.client_id = self._client_id
        self._next_id += 1
        data = request.SerializeToString()
        timeout_ms, retries = self._limits()
        self.counters.requests += 1
        reply: pb.Reply | None = None
        for attempt in range(retries + 1):
            if attempt:
                self.counters.retries += 1
                self._open()
            self.counters.attempts += 1
            assert self._sock is not None
            try:
                # never a blocking send: a REQ socket whose connection is not up (a refused
                # CURVE handshake) has no pipe to queue on, and send() would wait forever
                self._sock.send(data, zmq.NOBLOCK)
            except zmq.Again:
                time.sleep(timeout_ms / 1000.0)  # counts as a lost attempt
                continue
            got = self._wait(request.request_id, timeout_ms)
            if got is _LOST:
                continue  # resent at once on a new connection: the daemon answers it once
            if got is _REFUSED:
                self._refused(case)
            if got is _DEAD:
                break
            reply = got
            if reply is not None:
                break
        if reply is None:
            self.counters.timeouts += 1
            self._open()  # leave no request outstanding on the socket
            # cut short before it was ever up: it will not take this client; once it was up,
            # handshakes that die are a daemon going away (killed while one was under way)
            if not self._link.up and self._link.handshake_closed and not self._link.ever_up:
                self._link.handshake_closed = 0
                where = f"{case or 'request'}: lugred at {self.endpoint}"
                raise LugreRefused(
                    f"{where} closed every connection during the handshake: " +
                    ("it does not accept this client's key, or the server key is not its own"
                     if self._curve is not None else
                     "it may want CURVE keys (server_key= and key=, or LUGRE_SERVER_KEY and "
                     "LUGRE_KEY), or take no more connections"))
            if self._link.ever_up and not self._link.up:
                raise LugreGone(f"{case or 'request'}: {STOPPED_ANSWERING.format(self.endpoint)}")
            n = retries + 1
            raise LugreTimeout(f"{case or 'request'}: no reply from {self.endpoint} after {n} "
                               f"attempt{'s' if n > 1 else ''} of {timeout_ms} ms")
        if reply.HasField("error") and reply.error.code != pb.OK:
            raise LugreError.from_wire(reply.error, case)
        got = reply.WhichOneof("body")
        if got != case:
            raise LugreProtocolError(f"{case}: the reply carries {got!r}")
        return reply

    # ---- typed requests --------------------------------------------------------------------

    def hello(self) -> pb.HelloReply:
        """Checks that the daemon speaks lugre.v1; returns its version, limits and stream."""
        req = pb.Request(hello=pb.Hello(major=PROTOCOL_MAJOR, minor=PROTOCOL_MINOR,
                                        client=self.name))
        return self.call(req).hello

    def create(self, preset: str = "paper-fig4", params: Mapping[str, ParamValue] | None = None,
               *, dt: float = 0.0, method: int = pb.BDF, mode: int = pb.LOCKSTEP,
               realtime_factor: float = 0.0, stream: bool = False, decimation: int = 0,
               batch_samples: int = 0, ring_capacity: int = 0, label: str = "",
               shared: bool = False, idle_timeout_s: int = 0,
               solver: pb.SolverSettings | None = None, keep: bool = False) -> pb.SessionInfo:
        """Creates a session from a preset with parameter overrides; returns its SessionInfo.

        Zero values mean the server's defaults (dt 0.01 s, BDF, its ring capacity).
        ``stream`` publishes the trace on the PUB socket (and keeps it for read_trace).
        ``solver`` gives every solver setting (tolerances, max_step, fixed_step,
        max_internal_steps) instead of ``dt`` and ``method`` alone. ``keep``: the end of a
        ``with Client(...)`` block leaves this session on the daemon (see ``keep()``).
        """
        if solver is None:
            solver = pb.SolverSettings(method=method, dt=dt)
        elif dt or method != pb.BDF:
            raise ValueError("create: give dt and method inside solver=, not beside it")
        body = pb.Create(preset=preset, params=make_params(params), solver=solver, mode=mode,
                         realtime_factor=realtime_factor,
                         stream=pb.StreamSettings(enabled=stream, decimation=decimation,
                                                  batch_samples=batch_samples),
                         label=label, shared=shared, idle_timeout_s=idle_timeout_s,
                         ring_capacity=ring_capacity)
        return self._own(self.call(pb.Request(create=body)).create.info, keep)

    @contextmanager
    def session(self, preset: str = "paper-fig4",
                params: Mapping[str, ParamValue] | None = None,
                **create_args) -> Iterator[pb.SessionInfo]:
        """A session for the length of a ``with`` block: created as ``create`` does (the same
        arguments) and destroyed when the block ends, however it ends (an exception, Ctrl-C's
        KeyboardInterrupt, SystemExit), so an interrupted program leaves nothing on the
        daemon. A daemon that stopped answering is not asked (nothing is left there to
        clean up), and a failing Destroy does not hide the block's own exception.

        >>> with Client() as c, c.session("paper-fig4", label="tmp") as s:
        ...     c.step(s.id, expected_step=0, count=100)
        """
        info = self.create(preset, params, **create_args)
        try:
            yield info
        finally:
            if self._sock is not None and self.down_ms() == 0:
                try:
                    self.destroy(info.id)
                except (LugreError, LugreTimeout):
                    pass

    def step(self, session_id: int, expected_step: int, count: int = 1, *,
             vp: float | None = None, u: float = 0.0) -> pb.StepReply:
        """Advances a lockstep session by ``count`` steps of dt from step ``expected_step``.

        With ``vp`` given, the inputs (vp, u) apply before the first of these steps (one round
        trip per control cycle); ``u`` alone is refused here, since both are set together.
        Returns the state, outputs and events after the last step.

        ``expected_step`` is the step index the session must be at (the previous reply's
        ``step_index``): a retry never steps twice, and a Step from a stale index is
        FAILED_PRECONDITION with ``LugreError.current_step``.
        """
        if vp is None and u != 0.0:
            raise ValueError("step: u needs vp as well (the inputs are set together)")
        body = pb.Step(session_id=session_id, expected_step=expected_step, count=count)
        if vp is not None:
            body.set_inputs = True
            body.inputs.vp = vp
            body.inputs.u = u
        return self.call(pb.Request(step=body)).step

    def batch_step(self, steps) -> list:
        """Steps many sessions in one round trip (BatchStep), each as ``step`` would.

        ``steps`` holds one item per session: a tuple ``(session_id, expected_step[, count[,
        vp[, u]]])`` or a mapping with those keys (count defaults to 1; with vp the inputs
        (vp, u) apply before the first step). Returns a list in the same order with, for each
        item, its ``pb.StepReply`` or the ``LugreError`` that refused that item alone (the
        others were applied, exactly once under retries as for Step). Raises LugreError when
        the daemon refuses the whole batch (no items, a session twice, more steps in all than
        limits.max_steps_per_request).
        """
        body = pb.BatchStep()
        for item in steps:
            if isinstance(item, Mapping):
                sid, expected = item["session_id"], item["expected_step"]
                count, vp, u = item.get("count", 1), item.get("vp"), item.get("u", 0.0)
            else:
                t = tuple(item)
                if not 2 <= len(t) <= 5:
                    raise ValueError(f"batch_step: item {item!r} is not (session_id, "
                                     "expected_step[, count[, vp[, u]]])")
                sid, expected, count, vp, u = t + (None, None, 1, None, 0.0)[len(t):]
            st = body.steps.add(session_id=sid, expected_step=expected, count=count)
            if vp is not None:
                st.set_inputs = True
                st.inputs.vp = vp
                st.inputs.u = u
        results = self.call(pb.Request(batch_step=body)).batch_step.results
        if len(results) != len(body.steps):
            raise LugreProtocolError(f"batch_step: {len(results)} results for "
                                     f"{len(body.steps)} items")
        return [LugreError.from_wire(r.error, "batch_step")
                if r.HasField("error") and r.error.code != pb.OK else r.step for r in results]

    def set_inputs(self, session_id: int, vp: Optional[float] = None,
                   u: Optional[float] = None) -> int:
        """Sets the inputs from the next step on; returns that step (its index after it). An
        input not given keeps its value (one request either way)."""
        if vp is None and u is None:
            raise ValueError("set_inputs: give vp and/or u")
        if vp is not None and u is not None:
            body = pb.SetInputs(session_id=session_id, inputs=pb.Inputs(vp=vp, u=u))
        else:
            body = pb.SetInputs(session_id=session_id)
            if vp is not None:
                body.vp.value = vp
            if u is not None:
                body.u.value = u
        return self.call(pb.Request(set_inputs=body)).set_inputs.effective_step

    def get(self, session_id: int) -> pb.GetReply:
        """A session's info, parameters, inputs, state, outputs, metrics, counters and solver."""
        return self.call(pb.Request(get=pb.SessionRef(session_id=session_id))).get

    def destroy(self, session_id: int) -> pb.SessionInfo:
        """Destroys a session; returns its last SessionInfo. The client no longer owns it,
        also when the daemon says it is gone already (NOT_FOUND)."""
        try:
            info = self.call(
                pb.Request(destroy=pb.SessionRef(session_id=session_id))).destroy.info
        except LugreError as e:
            if e.code == pb.NOT_FOUND:
                self._owned.pop(session_id, None)
            raise
        self._owned.pop(session_id, None)
        return info

    def list_sessions(self) -> list[pb.SessionInfo]:
        """Every session the daemon has (with CURVE: that this key may see)."""
        return list(self.call(pb.Request(list=pb.List())).list.sessions)

    # ---- typed requests: list, configure, run, reset, snapshot, restore, linearize -------

    def list(self) -> list[pb.SessionInfo]:
        """Every session the daemon has (with CURVE: that this key may see); = list_sessions."""
        return self.list_sessions()

    def configure(self, session_id: int, params: Mapping[str, ParamValue] | None = None,
                  **more: ParamValue) -> pb.ConfigureReply:
        """Patches a session's parameters, all or nothing, from the next step on.

        ``params`` and keyword arguments name parameters as in ``lugre params``
        (``configure(sid, sigma2=0.5)``, ``configure(sid, {"law": "dahl"})``). Returns the new
        ``config_version`` and ``effective_step``, the first step (index after it) that uses
        the patch. An unknown name is NOT_FOUND, a value out of range INVALID_ARGUMENT, with
        ``LugreError.field`` = ``params.NAME``.
        """
        merged = dict(params or {})
        merged.update(more)
        if not merged:
            raise ValueError("configure: no parameter given")
        body = pb.Configure(session_id=session_id, params=make_params(merged))
        return self.call(pb.Request(configure=body)).configure

    def run(self, session_id: int, until: float = 0.0, *, stop: bool = False) -> pb.RunReply:
        """Starts a session advancing on its own and returns at once (``target_step``,
        ``target_t``); the trace streams as it goes.

        Lockstep: runs to simulated time ``until`` [s] in slices (``wait_idle`` waits for the
        end). Real time: (re)starts the daemon's clock, up to ``until`` (0: no end).
        ``stop=True`` stops a Run or pauses a real-time session. While it advances, Step is
        FAILED_PRECONDITION.
        """
        body = pb.Run(session_id=session_id, until=until, stop=stop)
        return self.call(pb.Request(run=body)).run

    def wait_idle(self, session_id: int, timeout_s: float = 60.0,
                  poll_s: float = 0.01) -> pb.GetReply:
        """Polls ``get`` until the session no longer advances on its own (a Run has ended);
        returns that GetReply. LugreTimeout after ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        while True:
            g = self.get(session_id)
            if not g.info.running:
                return g
            if time.monotonic() > deadline:
                raise LugreTimeout(f"session {session_id} still running after {timeout_s:g} s")
            time.sleep(poll_s)

    def reset(self, session_id: int) -> pb.SessionInfo:
        """Back to t = 0 with the preset's initial state and inputs (vp too); the parameters
        in force stay. Returns the SessionInfo (step_index 0)."""
        return self.call(pb.Request(reset=pb.SessionRef(session_id=session_id))).reset.info

    def snapshot(self, session_id: int) -> pb.SnapshotReply:
        """The session's whole state as opaque bytes (``snapshot``, with ``format_version`` and
        ``step_index``); ``restore`` takes them back, here or in another daemon."""
        return self.call(pb.Request(snapshot=pb.SessionRef(session_id=session_id))).snapshot

    def restore(self, snapshot: bytes | pb.SnapshotReply, *, into: int = 0,
                label: str = "", keep: bool = False) -> pb.SessionInfo:
        """Restores a snapshot: into session ``into`` (overwritten), or with ``into`` = 0 into
        a new session labelled ``label`` (a fork). The session continues exactly where the
        snapshot was taken. Returns its SessionInfo. A fork is this client's, as a Create's
        session is (``keep``: the end of a ``with Client(...)`` block leaves it). Restoring
        into a session cuts its trace there: the samples after the snapshot's time leave the
        ring (docs/failures.md)."""
        data = snapshot.snapshot if isinstance(snapshot, pb.SnapshotReply) else bytes(snapshot)
        body = pb.Restore(snapshot=data, session_id=into, label=label)
        info = self.call(pb.Request(restore=body)).restore.info
        return info if into else self._own(info, keep)

    def linearize(self, session_id: int = 0, *, preset: str = "",
                  params: Mapping[str, ParamValue] | None = None,
                  state: pb.State | Mapping[str, float] | None = None) -> "Linearization":
        """The Jacobian of the model and its eigenvalues: of a session (``session_id``), or
        of ``preset`` with ``params`` (``session_id`` 0). At ``state`` (a pb.State or a mapping
        of x, l, v, z) when given, else at the session's state (or the origin for a preset).
        The characteristic polynomial is always the one of the (l, v, z) block at the origin.
        """
        body = pb.Linearize(session_id=session_id, preset=preset, params=make_params(params))
        if state is not None:
            body.at_state = True
            if isinstance(state, pb.State):
                body.state.CopyFrom(state)
            else:
                body.state.CopyFrom(pb.State(**{k: float(v) for k, v in state.items()}))
        return Linearization.from_reply(self.call(pb.Request(linearize=body)).linearize)

    def stream_endpoint(self) -> str:
        """The daemon's stream (PUB) endpoint, from Hello, as reachable from here: a wildcard
        bind host (``*``, 0.0.0.0, [::]) is replaced by the host this client connects to."""
        return connectable(self.hello().stream_endpoint, self.endpoint)

    def stats(self) -> pb.StatsReply:
        """The daemon's counters: sessions, requests, steps, retries replayed, ..."""
        return self.call(pb.Request(stats=pb.Stats())).stats

    # ---- fit jobs (docs/fit.md, "In the daemon") ----------------------------------------

    def fit_start(self, columns: Mapping[str, Sequence[float]], free: Iterable[str] | str, *,
                  preset: str = "", params: Mapping[str, ParamValue] | None = None,
                  **kw: object) -> int:
        """Starts a fit job (see ``fit``) and returns its id at once."""
        body = fit_request(columns, free, preset=preset, params=make_params(params),
                           **kw)  # type: ignore[arg-type]
        return self.call(pb.Request(fit=body)).fit.job_id

    def fit_status(self, job_id: int) -> pb.FitStatusReply:
        """A fit job's state and progress (stage, iterations, evaluations, cost) and, once it
        is over, its ``result``. NOT_FOUND for another client's job or one dropped."""
        return self.call(pb.Request(fit_status=pb.FitJobRef(job_id=job_id))).fit_status

    def fit_cancel(self, job_id: int) -> pb.FitStatusReply:
        """Asks a fit job to stop; it ends CANCELLED at its next iteration."""
        return self.call(pb.Request(fit_cancel=pb.FitJobRef(job_id=job_id))).fit_cancel

    def fit(self, columns: Mapping[str, Sequence[float]], free: Iterable[str] | str, *,
            preset: str = "", params: Mapping[str, ParamValue] | None = None,
            bounds: Mapping[str, tuple[float, float]] | None = None,
            weights: Mapping[str, float] | None = None, starts: int = 0, stages: int = 0,
            max_iterations: int = 0, max_seconds: float = 0.0,
            progress: Callable[[pb.FitStatusReply], object] | None = None,
            poll_s: float = 0.2) -> dict:
        """Fits the ``free`` parameters of ``preset`` with ``params`` to a measured trace on
        the daemon (``lugre fit``) and returns the object ``lugre fit --json`` prints.

        ``columns`` maps t and the measured x, v, l, F, z (and the inputs vp, u) to equally
        long sequences; ``bounds`` maps a free parameter to (lo, hi), ``weights`` a column to
        its weight (default: 1 / its noise). ``progress`` is called with each FitStatusReply
        while the job runs (every ``poll_s``). A KeyboardInterrupt cancels the job and is
        raised again; a job that fails raises LugreError (SOLVER_FAILED). A job that did not
        converge (or was cancelled) returns its result with ``converged`` false and the
        ``reason``."""
        job = self.fit_start(columns, free, preset=preset, params=params, bounds=bounds,
                             weights=weights, starts=starts, stages=stages,
                             max_iterations=max_iterations, max_seconds=max_seconds)
        try:
            while True:
                st = self.fit_status(job)
                if progress is not None:
                    progress(st)
                if st.state != pb.FIT_RUNNING:
                    break
                time.sleep(poll_s)
        except KeyboardInterrupt:
            self.fit_cancel(job)
            raise
        if st.state == pb.FIT_FAILED or not st.HasField("result"):
            raise LugreError(pb.SOLVER_FAILED, st.message or "the fit job ended without a result",
                             request="fit")
        return result_dict(st.result)

    def read_trace(self, session_id: int, from_seq: int, max_samples: int = 0) -> pb.ReadTraceReply:
        """Samples kept in a session's ring from ``from_seq`` (0 max_samples: the server's bound).

        ``reply.batch.lost`` counts requested samples no longer in the ring.
        """
        body = pb.ReadTrace(session_id=session_id, from_seq=from_seq, max_samples=max_samples)
        return self.call(pb.Request(read_trace=body)).read_trace
