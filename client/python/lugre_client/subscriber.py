"""A SUB client of lugred's trace stream, gap-free per session.

Each stream message has two frames: the topic ``s/<session id>/`` and a serialized TraceBatch.
Samples carry sequence numbers, gap-free per session (``TraceBatch.first_seq`` is the first
one's). The Subscriber remembers the next sequence number it expects from each session; when a
batch starts past it (the subscription came late, or PUB dropped messages at its high-water
mark) it asks the daemon for the missing samples with ReadTrace, and counts as ``lost`` the ones
no longer in the session's ring buffer. Overlapping samples are dropped, so what ``poll``
returns is each session's samples in order, each once.

Against a CURVE daemon the SUB socket is a CurveZMQ client too: with the keys given, or else
those of the client it fills gaps with (as ``lugre_subscriber_new()`` does in C). A SUB whose
key is refused receives nothing (the handshake fails; there is no error to see).

Without an endpoint the Subscriber asks the daemon where its stream is (Hello): through its
client, or through ``$LUGRE_SERVER`` when that is set; else it connects to tcp://127.0.0.1:5556.
"""
from __future__ import annotations

import os
import time
import warnings
from collections.abc import Iterator
from dataclasses import dataclass

import zmq

from ._pb import pb
from .client import SERVER_ENV, Client, LugreError, LugreGone, LugreTimeout
from .curve import Certificate, CurveKeys, PathArg, apply, resolve
from .link import DEAD_AFTER_MS, STOPPED_ANSWERING, Link, heartbeats

DEFAULT_STREAM_ENDPOINT = "tcp://127.0.0.1:5556"
# TraceBatch's columns by their wire names (the wire calls the friction force F `friction`)
COLUMNS = ("t", "x", "v", "z", "l", "friction", "vp", "u")


def topic(session_id: int) -> bytes:
    """The topic of a session's stream ("s/1/"; the slash keeps s/1 from matching s/12)."""
    return f"s/{session_id}/".encode("ascii")


@dataclass(frozen=True)
class Sample:
    """One trace sample: its sequence number and the columns of TraceBatch.

    The names are those of the trace CSV, C (``lugre_sample``) and MATLAB: the friction force
    is ``F``. ``friction`` (its name on the wire, and this class's before) still reads it, with
    a DeprecationWarning.
    """

    seq: int
    t: float
    x: float
    v: float
    z: float
    l: float  # noqa: E741 - the model's name for the spring elongation
    F: float  # noqa: N815 - the friction force [N], column F of the trace CSV
    vp: float
    u: float

    @property
    def friction(self) -> float:
        """Deprecated: the friction force [N] is ``F``."""
        warnings.warn("Sample.friction is deprecated; use Sample.F (the trace CSV's column F)",
                      DeprecationWarning, stacklevel=2)
        return self.F


def samples(batch: pb.TraceBatch) -> Iterator[Sample]:
    """The samples of a batch, in order."""
    cols = [getattr(batch, c) for c in COLUMNS]
    for i in range(len(batch.t)):
        yield Sample(batch.first_seq + i, *(col[i] for col in cols))


def _tail(batch: pb.TraceBatch, skip: int) -> pb.TraceBatch:
    """batch without its first ``skip`` samples (events kept)."""
    out = pb.TraceBatch()
    out.CopyFrom(batch)
    out.first_seq = batch.first_seq + skip
    for c in COLUMNS:
        del getattr(out, c)[:skip]
    return out


@dataclass
class StreamStats:
    """What the Subscriber saw of one session."""

    next_seq: int | None = None  # the sequence number expected next (None: not known yet)
    batches: int = 0             # batches received on the stream
    samples: int = 0             # samples delivered, filled ones included
    gaps: int = 0                # holes in the sequence seen
    filled: int = 0              # samples fetched with ReadTrace
    lost: int = 0                # samples neither received nor in the ring any more
    duplicates: int = 0          # samples received twice and dropped


class Subscriber:
    """One SUB connection; ``client`` (optional) is used for gap filling with ReadTrace.

    Without a client, gaps are only counted (as lost). Not thread-safe; the client may be the
    one a lockstep controller steps with, in the same thread.

    CURVE: ``server_key`` and ``key`` as for Client, or ``curve`` (a CurveKeys); without them
    the client's keys (``client.curve``), or plaintext when there is no client or it has none.

    ``endpoint``: the daemon's PUB endpoint; None: the one the daemon names in Hello (asked
    through ``client``, or a Client of ``$LUGRE_SERVER``), else tcp://127.0.0.1:5556.
    """

    def __init__(self, endpoint: str | None = None, client: Client | None = None,
                 *, context: zmq.Context | None = None,
                 server_key: PathArg | Certificate | None = None,
                 key: PathArg | Certificate | tuple[str, str] | None = None,
                 curve: CurveKeys | None = None) -> None:
        curve = resolve(curve, server_key, key)
        if curve is None and client is not None:
            curve = client.curve
        if not endpoint:
            endpoint = self._discover(client, curve, context)
        self.endpoint = endpoint
        self.client = client
        self.curve = curve
        self.stats: dict[int, StreamStats] = {}
        self._ctx = context or zmq.Context.instance()
        self._sock = self._ctx.socket(zmq.SUB)
        self._sock.setsockopt(zmq.LINGER, 0)
        # A SUB never sends after subscribing: ZMTP heartbeats find a connection whose daemon
        # end was reset or given up in a partition; it is made again (as the C library does),
        # and the link's monitor says how long the daemon has been away (down_ms).
        heartbeats(self._sock)
        self._link = Link()
        try:
            apply(self._sock, curve)
            self._link.attach(self._ctx, self._sock)
            self._sock.connect(endpoint)
        except zmq.ZMQError as e:
            self._link.detach(self._sock)
            self._sock.close(linger=0)
            raise ValueError(f"cannot connect to {endpoint!r}: {e}") from e

    @staticmethod
    def _discover(client: Client | None, curve: CurveKeys | None,
                  context: zmq.Context | None) -> str:
        """The stream endpoint when none is given: Hello's, through the client or
        $LUGRE_SERVER; the default one without either."""
        if client is not None:
            return client.stream_endpoint()
        if not os.environ.get(SERVER_ENV):
            return DEFAULT_STREAM_ENDPOINT
        with Client(curve=curve, context=context, timeout_ms=2000, retries=1) as c:
            return c.stream_endpoint()

    def close(self) -> None:
        """Closes the socket."""
        self._link.detach(self._sock)
        self._sock.close(linger=0)

    def down_ms(self) -> int:
        """How long the stream's connection to the daemon has been down (ms): 0 while it is
        up, and before it was ever up (a wrong endpoint is not a daemon gone)."""
        return self._link.down_ms()

    def check(self) -> None:
        """Raises LugreGone ("lugred at EP stopped answering", EP the client's request
        endpoint when there is a client, else the stream's) once the connection has been down
        for DEAD_AFTER_MS; poll() calls it."""
        if self._link.down_ms() >= DEAD_AFTER_MS:
            ep = self.client.endpoint if self.client is not None else self.endpoint
            raise LugreGone(STOPPED_ANSWERING.format(ep))

    def __enter__(self) -> "Subscriber":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def subscribe(self, session_id: int, from_seq: int | None = None) -> None:
        """Follows a session. With ``from_seq`` (0: from the session's first sample) the samples
        before the first batch received are filled too; without it the stream starts with the
        first batch that arrives."""
        self._sock.setsockopt(zmq.SUBSCRIBE, topic(session_id))
        st = self.stats.setdefault(session_id, StreamStats())
        if from_seq is not None:
            st.next_seq = from_seq

    def subscribe_all(self) -> None:
        """Follows every session ("s/")."""
        self._sock.setsockopt(zmq.SUBSCRIBE, b"s/")

    def unsubscribe(self, session_id: int) -> None:
        """Stops following a session (its stats stay)."""
        self._sock.setsockopt(zmq.UNSUBSCRIBE, topic(session_id))

    # ---- receiving -------------------------------------------------------------------------

    def poll(self, timeout_ms: int = 0) -> list[pb.TraceBatch]:
        """Waits up to ``timeout_ms`` for a message, then takes every queued one; returns the
        batches in order with gaps filled and overlaps removed (possibly an empty list).
        Raises LugreGone when the daemon stopped answering (see check())."""
        out: list[pb.TraceBatch] = []
        self.check()
        wait = timeout_ms
        if self._link.mon is not None and wait:
            # the monitor's events wake the wait too: a lost daemon is heard of at once
            poller = zmq.Poller()
            poller.register(self._sock, zmq.POLLIN)
            poller.register(self._link.mon, zmq.POLLIN)
            ready = dict(poller.poll(wait))
            wait = 0
            if self._sock not in ready:
                self.check()
                return out
        while self._sock.poll(wait, zmq.POLLIN):
            wait = 0
            frames = self._sock.recv_multipart()
            if len(frames) != 2 or not frames[0].startswith(b"s/"):
                continue
            batch = pb.TraceBatch.FromString(frames[1])
            out.extend(self._accept(batch))
        return out

    def drain(self, session_id: int, next_seq: int, timeout_ms: int = 1000) -> list[pb.TraceBatch]:
        """Receives until the session's samples before ``next_seq`` are all in (for instance
        ``GetReply.counters.next_seq`` after the last Step), filling what the stream has not
        brought within ``timeout_ms`` with ReadTrace."""
        out: list[pb.TraceBatch] = []
        st = self.stats.setdefault(session_id, StreamStats())
        deadline = time.monotonic() + timeout_ms / 1000
        while st.next_seq is None or st.next_seq < next_seq:
            left = int((deadline - time.monotonic()) * 1000)
            if left <= 0:
                break
            out.extend(self.poll(min(left, 50)))
        if st.next_seq is None:
            st.next_seq = 0
        out.extend(self._fill(session_id, st, next_seq))
        return out

    def _accept(self, batch: pb.TraceBatch) -> list[pb.TraceBatch]:
        sid = batch.session_id
        st = self.stats.setdefault(sid, StreamStats())
        st.batches += 1
        n = len(batch.t)
        out: list[pb.TraceBatch] = []
        if st.next_seq is not None and batch.first_seq > st.next_seq:
            st.gaps += 1
            out.extend(self._fill(sid, st, batch.first_seq))
        if st.next_seq is not None and batch.first_seq < st.next_seq:
            skip = st.next_seq - batch.first_seq
            st.duplicates += min(skip, n)
            if skip >= n:
                return out
            batch = _tail(batch, skip)
        st.next_seq = batch.first_seq + len(batch.t)
        st.samples += len(batch.t)
        out.append(batch)
        return out

    def _fill(self, sid: int, st: StreamStats, until: int) -> list[pb.TraceBatch]:
        """ReadTrace batches for [st.next_seq, until); advances st.next_seq to until."""
        out: list[pb.TraceBatch] = []
        assert st.next_seq is not None
        while st.next_seq < until:
            want = until - st.next_seq
            if self.client is None:
                st.lost += want
                break
            try:
                b = self.client.read_trace(sid, st.next_seq, want).batch
            except (LugreError, LugreTimeout):
                st.lost += want
                break
            if b.first_seq > st.next_seq:  # the oldest of them have left the ring
                st.lost += min(b.first_seq, until) - st.next_seq
                st.next_seq = min(b.first_seq, until)
                continue  # ask again from there with the exact count
            n = min(len(b.t), want)
            if n == 0:  # the daemon has no more of them
                st.lost += want
                break
            if n < len(b.t):
                b = _tail(b, 0)
                for c in COLUMNS:
                    del getattr(b, c)[n:]
            st.next_seq += n
            st.filled += n
            st.samples += n
            out.append(b)
        st.next_seq = max(st.next_seq, until)
        return out
