"""Connect to a Dask scheduler, or fail within seconds with one line that says why.

``distributed.Client(address, timeout=15)`` alone does not honour its timeout for every
endpoint: a port that accepts connections but never answers hangs for minutes; an HTTP
server's reply is read as a frame length (``MemoryError: Unable to allocate 3.07 EiB``);
``ucx://`` gives a ``TypeError`` and ``tcp://HOST:abc`` an ``int()`` error, each as a
traceback. :func:`connect` therefore

1. checks the address itself: ``tcp://HOST:PORT``, ``tls://HOST:PORT`` or ``HOST:PORT``
   (which dask reads as tcp), with an integer PORT in 1-65535;
2. probes the endpoint with a plain socket: it must accept a TCP connection and, for tcp,
   must speak first in Dask's framing. A scheduler writes its handshake as soon as a
   connection opens, without waiting for the client (``Listener.on_connection`` in
   ``distributed/comm/core.py``, called from ``TCPListener._handle_stream`` in
   ``distributed/comm/tcp.py``); an HTTP server or a silent port sends nothing until it
   gets a request, so silence means "not a Dask scheduler";
3. creates the ``Client`` (``set_as_default=False``: the run hands it around itself) under a
   hard deadline, in a daemon thread, and turns any exception it raises into the same
   one-line :class:`ValueError`.

Every failure is ``ValueError("--scheduler 'ADDRESS': REASON")``, which the CLI prints as
``tendon study run: error: ...`` (exit 2).

Why step 2 reads Dask's frame header rather than only checking that the port accepts a TCP
connection: ``tests/test_studies_cluster.py`` requires a port that accepts connections but is
not a scheduler (a silent port, an HTTP server, an SSH server) to fail within seconds, saying
"not a Dask scheduler"; after a bare TCP connect ``Client`` would wait out its whole timeout
on a silent port (15 s by default) and read an HTTP reply as a frame length. The check reads
the first 16 bytes and the frame lengths only, never a message body, and needs nothing from
``distributed`` itself.
"""

from __future__ import annotations

import re
import socket
import struct
import threading
import time

from distributed import Client

__all__ = ["connect"]

SCHEMES = ("tcp", "tls")
_EXPECTED = "expected tcp://HOST:PORT or tls://HOST:PORT"
# HOST: a bracketed IPv6 literal, or a name / IPv4 address without ':', '/', '@' or spaces
_LOCATION = re.compile(r"(?P<host>\[[0-9A-Fa-f:.%\w]+\]|[^\s:/\[\]@?#]+):(?P<port>[^:]*)")
# distributed/comm/tcp.py frames a message as: native "Q" byte count of what follows in one
# read (the prelude and the small frames), then the prelude itself (protocol/utils.py
# pack_frames_prelude): "Q" number of frames, then one "Q" length per frame.
_Q = struct.Struct("Q")
_MAX_FRAMES = 1024
_MAX_HANDSHAKE_BYTES = 16 * 2**20  # a handshake is a small dict: ~60 bytes
_PROBE_WAIT_S = 5.0  # for the TCP connect, then for the first handshake bytes


def connect(address: str, timeout_s: float = 15.0) -> Client:
    """A ``distributed.Client`` connected to the scheduler at ``address``.

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT``, ``tls://HOST:PORT`` or ``HOST:PORT`` (tcp). For tls the
        security settings come from the dask configuration, as for ``Client``.
    timeout_s : float
        Upper bound on the whole attempt, in seconds (plus about a second of grace).
        The probe waits at most ``min(5, timeout_s / 3)`` s for the TCP connect and as
        long again for the scheduler's handshake.

    Raises
    ------
    ValueError
        One line naming ``address`` and the reason: a malformed address, a host that does
        not resolve, a refused or unanswered connection, a peer that is not a Dask
        scheduler, or any error or timeout of ``Client`` itself.
    """
    start = time.monotonic()
    if not timeout_s > 0:
        raise ValueError(f"`timeout_s` must be > 0; got {timeout_s!r}")
    scheme, host, port = _parse(address)
    wait = min(_PROBE_WAIT_S, timeout_s / 3)
    try:
        _within(2 * wait + 1, lambda: _probe(host, port, wait, expect_handshake=scheme == "tcp"))
    except _Unfit as exc:
        raise _error(address, str(exc)) from None
    except TimeoutError:  # name resolution that does not return (socket timeouts do not cover it)
        raise _error(address, f"no answer within {2 * wait + 1:.0f} s (host name resolution or connect)") from None
    url = f"{scheme}://{host if ':' not in host else f'[{host}]'}:{port}"
    client_timeout = max(timeout_s - (time.monotonic() - start), 1.0)
    made: list[Client] = []
    try:
        # the +1 s lets Client's own timeout report first; the deadline is for when it does not
        client = _within(
            client_timeout + 1,
            lambda: _StartedClient(url, timeout=client_timeout, set_as_default=False, made=made),
            on_late=_close_quietly,
        )
    except TimeoutError:
        _dispose_failed(made)
        raise _error(address, f"the Dask client did not connect within {client_timeout:.0f} s") from None
    except Exception as exc:  # MemoryError, TypeError, OSError, CommClosedError, ...
        _dispose_failed(made)
        raise _error(address, f"the Dask client failed: {_one_line(exc)}") from None
    made.clear()
    return client


class _StartedClient(Client):
    """A ``Client`` that appends itself to ``made`` when it starts (``Client.start``, called by its
    constructor before it connects), so that one whose constructor fails or hangs can still be closed."""

    def __init__(self, *args, made: list, **kwargs):
        self._made = made
        super().__init__(*args, **kwargs)

    def start(self, **kwargs):
        self._made.append(self)
        return super().start(**kwargs)


def _dispose_failed(made: list[Client]) -> None:
    """Close the Client that failed to start, now, while its event loop still runs.

    If it fails or hangs, the half-made object lingers (the exception's traceback and its own
    callbacks hold it), and at interpreter exit its ``__del__`` closes it through a loop that no
    longer runs: a wait of twice its timeout and an "Exception ignored" traceback.
    """
    for client in made:
        if client.status != "running":
            _close_quietly(client)
    made.clear()


class _Unfit(Exception):
    """The endpoint is not a reachable Dask scheduler; the message says why."""


def _error(address: str, reason: str) -> ValueError:
    return ValueError(f"--scheduler {address!r}: {reason}")


def _parse(address: str) -> tuple[str, str, int]:
    """``(scheme, host, port)`` of a scheduler address; host without IPv6 brackets."""
    scheme, sep, location = address.partition("://")
    if not sep:
        scheme, location = "tcp", address
    if scheme not in SCHEMES:
        raise _error(address, f"{_EXPECTED} (scheme {scheme!r} is not supported)")
    match = _LOCATION.fullmatch(location)
    if match is None:
        raise _error(address, f"{_EXPECTED} (no HOST:PORT after the scheme)" if sep else _EXPECTED)
    text = match["port"]
    if not (text.isascii() and text.isdigit()):
        raise _error(address, f"{_EXPECTED} (port {text!r} is not an integer)")
    port = int(text)
    if not 1 <= port <= 65535:
        raise _error(address, f"{_EXPECTED} (port {port} is not in 1-65535)")
    return scheme, match["host"].strip("[]"), port


def _probe(host: str, port: int, wait: float, expect_handshake: bool) -> None:
    """Raise :class:`_Unfit` unless ``host:port`` accepts a connection (and, if
    ``expect_handshake``, starts it with a plausible Dask frame header)."""
    try:
        sock = socket.create_connection((host, port), timeout=wait)
    except socket.gaierror as exc:
        raise _Unfit(f"cannot resolve host {host!r} ({exc.strerror})") from None
    except ConnectionRefusedError:
        raise _Unfit("connection refused: nothing listens on that port") from None
    except TimeoutError:
        raise _Unfit(f"no answer to a TCP connect within {wait:g} s (host down, or a firewall?)") from None
    except OSError as exc:
        raise _Unfit(f"cannot connect ({exc.strerror or exc})") from None
    with sock:
        if not expect_handshake:
            return
        deadline = time.monotonic() + wait
        header = _receive(sock, 2 * _Q.size, deadline, wait)
        total, n_frames = struct.unpack("QQ", header)
        if not (1 <= n_frames <= _MAX_FRAMES and _Q.size * (1 + n_frames) <= total <= _MAX_HANDSHAKE_BYTES):
            raise _Unfit(f"not a Dask scheduler: it sent {header!r}, which is not a Dask frame header")
        lengths = struct.unpack(f"{n_frames}Q", _receive(sock, _Q.size * n_frames, deadline, wait))
        if total > _Q.size * (1 + n_frames) + sum(lengths):
            raise _Unfit("not a Dask scheduler: its first message has inconsistent frame lengths")


def _receive(sock: socket.socket, n: int, deadline: float, wait: float) -> bytes:
    """Exactly ``n`` bytes from ``sock`` before ``deadline``, or :class:`_Unfit`."""
    data = b""
    while len(data) < n:
        sock.settimeout(max(deadline - time.monotonic(), 0.001))
        try:
            chunk = sock.recv(n - len(data))
        except TimeoutError:
            raise _Unfit(
                f"not a Dask scheduler: the port accepts connections but sent no Dask handshake within {wait:g} s "
                "(a scheduler sends one at once; an HTTP server waits for a request; for a TLS scheduler use tls://)"
            ) from None
        except OSError as exc:
            raise _Unfit(f"the connection failed before a Dask handshake ({exc.strerror or exc})") from None
        if not chunk:
            raise _Unfit("not a Dask scheduler: it closed the connection without a Dask handshake")
        data += chunk
    return data


def _within(seconds: float, func, on_late=None):
    """``func()`` run in a daemon thread: its result or its exception, or ``TimeoutError``
    after ``seconds``. The thread is left behind then (a daemon: it cannot delay exit), and a
    result it returns later is passed to ``on_late``."""
    lock = threading.Lock()
    finished = threading.Event()
    state: dict = {}

    def run():
        try:
            outcome = (True, func())
        except BaseException as exc:  # handed to the caller, whatever it is
            outcome = (False, exc)
        with lock:
            state["outcome"] = outcome
            late = state.get("abandoned", False)
        finished.set()
        if late and outcome[0] and on_late is not None:
            on_late(outcome[1])

    threading.Thread(target=run, name="tendon-dask-connect", daemon=True).start()
    finished.wait(seconds)
    with lock:
        if "outcome" not in state:
            state["abandoned"] = True
            raise TimeoutError
        ok, value = state["outcome"]
    if ok:
        return value
    raise value


def _close_quietly(client: Client) -> None:
    try:
        client.close(timeout=2)
    except Exception:  # nothing to report to: the caller has given up
        pass


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or "(no message)"
    if len(text) > 300:
        text = text[:297] + "..."
    return f"{type(exc).__name__}: {text}"
