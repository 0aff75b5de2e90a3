"""Is the daemon at the other end of a socket still there? As the C library's link.c.

A socket monitor reports the ZMTP handshakes and disconnections of the socket's connection;
libzmq's heartbeats (answered by the daemon's I/O thread even while it is busy stepping) turn
a daemon that is frozen or cut off into a disconnection, and a killed one closes its TCP
connection at once. inproc:// reports nothing: such a link is never "up" and never judged.
"""
from __future__ import annotations

import itertools
import struct
import time

import zmq

HEARTBEAT_IVL_MS = 500      # ZMTP PING on the connection
HEARTBEAT_TIMEOUT_MS = 1500  # no traffic for this long: the connection is dead
HEARTBEAT_TTL_MS = 6000      # the daemon drops a client silent for this long
DEAD_AFTER_MS = 1500         # down this long: the daemon stopped answering
STOPPED_ANSWERING = "lugred at {} stopped answering"  # the words every program uses

_EVENTS = (zmq.EVENT_HANDSHAKE_SUCCEEDED | zmq.EVENT_DISCONNECTED
           | zmq.EVENT_HANDSHAKE_FAILED_PROTOCOL | zmq.EVENT_HANDSHAKE_FAILED_AUTH
           | zmq.EVENT_HANDSHAKE_FAILED_NO_DETAIL)
MECHANISM_MISMATCH = 0x11000002  # ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH
AUTH_REFUSED = -1
_serial = itertools.count(1)


def heartbeats(sock: zmq.Socket) -> None:
    """Sets the heartbeat options on sock (before it connects)."""
    sock.setsockopt(zmq.HEARTBEAT_IVL, HEARTBEAT_IVL_MS)
    sock.setsockopt(zmq.HEARTBEAT_TIMEOUT, HEARTBEAT_TIMEOUT_MS)
    sock.setsockopt(zmq.HEARTBEAT_TTL, HEARTBEAT_TTL_MS)


class Link:
    """The state of one socket's connection, kept across the sockets a retry opens."""

    def __init__(self) -> None:
        self.mon: zmq.Socket | None = None
        self.up = False
        self.ever_up = False
        self.down_since = 0.0
        self.handshake_error = 0
        self.handshake_closed = 0  # handshakes the peer cut short since the last success

    def attach(self, ctx: zmq.Context, sock: zmq.Socket) -> None:
        """Starts monitoring sock (before it connects)."""
        addr = f"inproc://lugre-link-py-{id(self)}-{next(_serial)}"
        sock.monitor(addr, _EVENTS)
        mon = ctx.socket(zmq.PAIR)
        mon.setsockopt(zmq.LINGER, 0)
        mon.connect(addr)
        self.mon = mon
        if self.up:  # a new socket has no connection yet: its absence counts from now
            self.up = False
            self.down_since = time.monotonic()

    def detach(self, sock: zmq.Socket) -> None:
        if self.mon is None:
            return
        try:
            sock.disable_monitor()
        except zmq.ZMQError:
            pass
        self.mon.close(linger=0)
        self.mon = None

    def drain(self) -> None:
        """Reads the events waiting."""
        while self.mon is not None and self.mon.poll(0, zmq.POLLIN):
            frames = self.mon.recv_multipart()
            if not frames or len(frames[0]) < 6:
                continue
            ev, value = struct.unpack("=HI", frames[0][:6])
            if ev == zmq.EVENT_HANDSHAKE_SUCCEEDED:
                self.up = self.ever_up = True
                self.handshake_error = self.handshake_closed = 0
            elif ev == zmq.EVENT_DISCONNECTED:
                if self.up:
                    self.down_since = time.monotonic()
                self.up = False
            elif ev == zmq.EVENT_HANDSHAKE_FAILED_AUTH:
                self.handshake_error = AUTH_REFUSED
            elif ev == zmq.EVENT_HANDSHAKE_FAILED_PROTOCOL:
                self.handshake_error = value
            elif ev == zmq.EVENT_HANDSHAKE_FAILED_NO_DETAIL:
                # a daemon refusing the mechanism can close before its greeting is read
                self.handshake_closed += 1

    def down_ms(self) -> int:
        """How long the connection has been down: 0 while it is up or before it was ever up."""
        self.drain()
        if self.up or not self.ever_up:
            return 0
        return max(1, int((time.monotonic() - self.down_since) * 1000))
