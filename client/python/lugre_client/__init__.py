"""lugre_client: a Python client of lugred over lugre.v1 (ZeroMQ + protobuf).

``Client`` sends Requests on a REQ socket with timeouts and Lazy Pirate retries and raises
``LugreError`` for the daemon's errors; ``Subscriber`` follows the PUB trace stream with
per-session sequence tracking and ReadTrace gap filling; ``pb`` is the generated lugre.v1 module.
Both speak CurveZMQ when given keys (``CurveKeys``, certificate files from ``lugre keygen``).
"""
from ._pb import pb
from .client import (DEFAULT_ENDPOINT, SERVER_ENV, Client, Counters, Linearization, LugreError,
                     LugreGone, LugreProtocolError, LugreRefused, LugreTimeout,
                     default_endpoint, make_params)
from .link import DEAD_AFTER_MS, STOPPED_ANSWERING
from .curve import (Certificate, CertificateError, CurveKeys, is_z85_key, load_certificate,
                    parse_certificate)
from .fit import fit_request, result_dict
from .subscriber import DEFAULT_STREAM_ENDPOINT, Sample, StreamStats, Subscriber, samples, topic

__all__ = [
    "pb", "Client", "Counters", "LugreError", "LugreProtocolError", "LugreTimeout", "make_params",
    "LugreGone", "LugreRefused", "DEAD_AFTER_MS", "STOPPED_ANSWERING",
    "Linearization", "SERVER_ENV", "default_endpoint",
    "Subscriber", "StreamStats", "Sample", "samples", "topic",
    "DEFAULT_ENDPOINT", "DEFAULT_STREAM_ENDPOINT",
    "Certificate", "CertificateError", "CurveKeys", "is_z85_key", "load_certificate",
    "parse_certificate", "fit_request", "result_dict",
]
