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
"""
from __future__ import annotations

import secrets
import time
from collections.abc import Mapping
from dataclasses import dataclass

import zmq
from google.protobuf.message import DecodeError

from ._pb import pb
from .curve import Certificate, CurveKeys, PathArg, apply, resolve

DEFAULT_ENDPOINT = "tcp://127.0.0.1:5555"
PROTOCOL_MAJOR = 1
PROTOCOL_MINOR = 1  # lugre.v1.1: Request.client_id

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


class LugreProtocolError(RuntimeError):
    """A reply that does not decode, has the wrong shape, or answers another request."""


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


class Client:
    """One REQ connection to a daemon's request endpoint. Not thread-safe: one per thread.

    >>> with Client("tcp://127.0.0.1:5555") as c:
    ...     info = c.create("paper-fig4")
    ...     r = c.step(info.id, expected_step=0, count=100, vp=2.0)
    """

    def __init__(self, endpoint: str = DEFAULT_ENDPOINT, *, timeout_ms: int = 5000,
                 retries: int = 3, name: str = "lugre_client.py",
                 context: zmq.Context | None = None,
                 server_key: PathArg | Certificate | None = None,
                 key: PathArg | Certificate | tuple[str, str] | None = None,
                 curve: CurveKeys | None = None) -> None:
        """``server_key``: the daemon's public certificate file or its Z85 key; ``key``: this
        client's pair, ``NAME`` as written by ``lugre keygen NAME`` (reads ``NAME_secret``) or
        a ``(public, secret)`` pair of Z85 keys; or ``curve``, keys already loaded (for
        instance ``CurveKeys.load(a, b, environ=os.environ)``). Both or neither: a bad or
        missing key raises CertificateError (a ValueError) here, before anything is sent."""
        if timeout_ms <= 0 or retries < 0:
            raise ValueError("timeout_ms must be > 0 and retries >= 0")
        self._curve = resolve(curve, server_key, key)
        self.endpoint = endpoint
        self.timeout_ms = timeout_ms
        self.retries = retries
        self.name = name
        self.counters = Counters()
        self._ctx = context or zmq.Context.instance()
        self._sock: zmq.Socket | None = None
        # Ids are unique per client; a random start keeps a restarted client from matching
        # the reply a session cached for its predecessor.
        self._next_id = secrets.randbits(48) + 1
        # Drawn once per client: with (client_id, request_id) the daemon knows a retry.
        client_id = 0
        while client_id == 0:
            client_id = secrets.randbits(64)
        self._client_id = client_id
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
            self._sock.close(linger=0)
        s = self._ctx.socket(zmq.REQ)
        s.setsockopt(zmq.LINGER, 0)
        s.setsockopt(zmq.RECONNECT_IVL, 100)
        s.setsockopt(zmq.RECONNECT_IVL_MAX, 1000)
        s.setsockopt(zmq.CONNECT_TIMEOUT, self.timeout_ms)
        apply(s, self._curve)  # on every socket, the ones a retry opens too
        try:
            s.connect(self.endpoint)
        except zmq.ZMQError as e:
            s.close(linger=0)
            raise ValueError(f"cannot connect to {self.endpoint!r}: {e}") from e
        self._sock = s

    def close(self) -> None:
        """Closes the socket (the shared ZeroMQ context stays)."""
        if self._sock is not None:
            self._sock.close(linger=0)
            self._sock = None

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---- one request -----------------------------------------------------------------------

    def _wait(self, request_id: int) -> pb.Reply | None:
        """The reply to request_id, or None when none came within the timeout."""
        assert self._sock is not None
        deadline = time.monotonic() + self.timeout_ms / 1000
        while True:
            left_ms = max(0, int((deadline - time.monotonic()) * 1000))
            if not self._sock.poll(left_ms, zmq.POLLIN):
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

    def call(self, request: pb.Request) -> pb.Reply:
        """Sends request (its request_id and client_id are set here) and returns the Reply.

        The request is serialized once: every attempt sends the same bytes.

        Raises LugreError when the Reply carries an error, LugreTimeout when no reply came
        after 1 + retries attempts, LugreProtocolError on a malformed reply.
        """
        if self._sock is None:
            self._open()
        case = request.WhichOneof("body") or ""
        request.request_id = self._next_id
        request.client_id = self._client_id
        self._next_id += 1
        data = request.SerializeToString()
        self.counters.requests += 1
        reply: pb.Reply | None = None
        for attempt in range(self.retries + 1):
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
                time.sleep(self.timeout_ms / 1000.0)  # counts as a lost attempt
                continue
            reply = self._wait(request.request_id)
            if reply is not None:
                break
        if reply is None:
            self.counters.timeouts += 1
            self._open()  # leave no request outstanding on the socket
            n = self.retries + 1
            raise LugreTimeout(f"{case or 'request'}: no reply from {self.endpoint} after {n} "
                               f"attempt{'s' if n > 1 else ''} of {self.timeout_ms} ms")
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
               shared: bool = False, idle_timeout_s: int = 0) -> pb.SessionInfo:
        """Creates a session from a preset with parameter overrides; returns its SessionInfo.

        Zero values mean the server's defaults (dt 0.01 s, BDF, its ring capacity).
        ``stream`` publishes the trace on the PUB socket (and keeps it for read_trace).
        """
        body = pb.Create(preset=preset, params=make_params(params),
                         solver=pb.SolverSettings(method=method, dt=dt), mode=mode,
                         realtime_factor=realtime_factor,
                         stream=pb.StreamSettings(enabled=stream, decimation=decimation,
                                                  batch_samples=batch_samples),
                         label=label, shared=shared, idle_timeout_s=idle_timeout_s,
                         ring_capacity=ring_capacity)
        return self.call(pb.Request(create=body)).create.info

    def step(self, session_id: int, expected_step: int, count: int = 1, *,
             vp: float | None = None, u: float = 0.0) -> pb.StepReply:
        """Advances a lockstep session by ``count`` steps of dt from step ``expected_step``.

        With ``vp`` given, the inputs (vp, u) apply before the first of these steps (one round
        trip per control cycle). Returns the state, outputs and events after the last step.
        """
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

    def set_inputs(self, session_id: int, vp: float, u: float = 0.0) -> int:
        """Sets the inputs from the next step on; returns that step (its index after it)."""
        body = pb.SetInputs(session_id=session_id, inputs=pb.Inputs(vp=vp, u=u))
        return self.call(pb.Request(set_inputs=body)).set_inputs.effective_step

    def get(self, session_id: int) -> pb.GetReply:
        """A session's info, parameters, inputs, state, outputs, metrics, counters and solver."""
        return self.call(pb.Request(get=pb.SessionRef(session_id=session_id))).get

    def destroy(self, session_id: int) -> pb.SessionInfo:
        """Destroys a session; returns its last SessionInfo."""
        return self.call(pb.Request(destroy=pb.SessionRef(session_id=session_id))).destroy.info

    def list_sessions(self) -> list[pb.SessionInfo]:
        """Every session the daemon has (with CURVE: that this key may see)."""
        return list(self.call(pb.Request(list=pb.List())).list.sessions)

    def stats(self) -> pb.StatsReply:
        """The daemon's counters: sessions, requests, steps, retries replayed, ..."""
        return self.call(pb.Request(stats=pb.Stats())).stats

    def read_trace(self, session_id: int, from_seq: int, max_samples: int = 0) -> pb.ReadTraceReply:
        """Samples kept in a session's ring from ``from_seq`` (0 max_samples: the server's bound).

        ``reply.batch.lost`` counts requested samples no longer in the ring.
        """
        body = pb.ReadTrace(session_id=session_id, from_seq=from_seq, max_samples=max_samples)
        return self.call(pb.Request(read_trace=body)).read_trace
