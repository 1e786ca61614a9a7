"""Connecting to a Dask scheduler: every bad endpoint fails within seconds with one line.

The endpoints that used to hang are tried in a subprocess with a timeout of our own, so a
regression fails the test instead of stalling the suite; that also checks that the process
can exit at once after the failure (no thread or event loop left holding it).
"""

from __future__ import annotations

import http.server
import socket
import struct
import subprocess
import sys
import threading
import time

import pytest

from tendon_model.studies.cluster import connect

TENDON = [sys.executable, "-m", "tendon_model"]
STUDY = """
name = "tiny"
budget = 20
[seeds]
root = 1
count = 1
[[run]]
algorithm = "slsqp"
"""
# connect() in a fresh interpreter: prints "SECONDS MESSAGE" for the ValueError
CONNECT = """
import sys, time
from tendon_model.studies.cluster import connect
start = time.monotonic()
try:
    connect(sys.argv[1], timeout_s=float(sys.argv[2]))
except ValueError as exc:
    print(f"{time.monotonic() - start:.2f} {exc}")
else:
    print("connected")
"""


def _serve(sock: socket.socket, greeting: bytes | None) -> None:
    held = []  # keep accepted connections open: the peer sees an endpoint that does not answer
    while True:
        try:
            conn, _ = sock.accept()
        except OSError:  # the listening socket was closed: the test is over
            break
        held.append(conn)
        if greeting:
            conn.sendall(greeting)
    for conn in held:
        conn.close()


@pytest.fixture
def tcp_server():
    """``start(greeting=None)``: the port of a server that accepts connections, sends ``greeting``
    (or nothing), then never answers."""
    sockets = []

    def start(greeting: bytes | None = None) -> int:
        sock = socket.create_server(("127.0.0.1", 0))
        sockets.append(sock)
        threading.Thread(target=_serve, args=(sock, greeting), daemon=True).start()
        return sock.getsockname()[1]

    yield start
    for sock in sockets:
        sock.close()


@pytest.fixture
def silent_port(tcp_server):
    return tcp_server()


@pytest.fixture
def http_port():
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    yield server.server_address[1]
    server.shutdown()
    server.server_close()


def closed_port() -> int:
    with socket.create_server(("127.0.0.1", 0)) as sock:
        return sock.getsockname()[1]


def connect_in_subprocess(address: str, timeout_s: float, limit_s: float) -> tuple[float, str]:
    """(wall time of the whole process, its one line of output); fails if it outlives ``limit_s``."""
    start = time.monotonic()
    try:
        proc = subprocess.run(
            [sys.executable, "-c", CONNECT, address, str(timeout_s)], capture_output=True, text=True, timeout=limit_s
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"connect({address!r}) still running after {limit_s} s")
    wall = time.monotonic() - start
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1, proc.stdout
    return wall, lines[0]


def assert_fails_fast(address: str, within_s: float = 3.0, **kwargs) -> str:
    start = time.monotonic()
    with pytest.raises(ValueError) as info:
        connect(address, **kwargs)
    elapsed = time.monotonic() - start
    message = str(info.value)
    assert repr(address) in message and "\n" not in message
    assert elapsed < within_s, f"took {elapsed:.1f} s: {message}"
    return message


def test_silent_port_fails_within_seconds_and_the_process_exits(silent_port):
    address = f"tcp://127.0.0.1:{silent_port}"
    wall, line = connect_in_subprocess(address, timeout_s=3, limit_s=10)  # probe waits 1 s
    assert repr(address) in line and "no Dask handshake within 1 s" in line
    assert wall < 6, f"the process took {wall:.1f} s"


def test_http_server_is_not_a_scheduler(http_port):
    address = f"tcp://127.0.0.1:{http_port}"
    wall, line = connect_in_subprocess(address, timeout_s=3, limit_s=10)
    assert repr(address) in line and "not a Dask scheduler" in line and "MemoryError" not in line
    assert wall < 6, f"the process took {wall:.1f} s"


def test_handshake_then_silence_is_cut_by_the_overall_deadline(tcp_server):
    """A peer that passes the probe (a valid handshake frame) but then never answers: the
    Client itself would wait; the deadline stops it and the process still exits at once."""
    msgpack = pytest.importorskip("msgpack")  # what a scheduler's handshake frame holds
    body = msgpack.packb({"compression": None, "python": list(sys.version_info[:3]), "pickle-protocol": 5})
    port = tcp_server(struct.pack("QQQ", 16 + len(body), 1, len(body)) + body)
    address = f"tcp://127.0.0.1:{port}"
    wall, line = connect_in_subprocess(address, timeout_s=2, limit_s=10)
    assert repr(address) in line and "the Dask client did not connect within 2 s" in line
    assert wall < 6, f"the process took {wall:.1f} s"


def test_peer_that_speaks_another_protocol_first(tcp_server):
    port = tcp_server(b"SSH-2.0-OpenSSH_9.2p1\r\n")
    assert "not a Dask frame header" in assert_fails_fast(f"tcp://127.0.0.1:{port}")


def test_closed_port_is_refused_at_once():
    address = f"tcp://127.0.0.1:{closed_port()}"
    assert "connection refused" in assert_fails_fast(address, within_s=1)


@pytest.mark.parametrize(
    ("address", "reason"),
    [
        ("ucx://127.0.0.1:1", "scheme 'ucx' is not supported"),
        ("tcp://127.0.0.1:abc", "port 'abc' is not an integer"),
        ("tcp://127.0.0.1:0", "port 0 is not in 1-65535"),
        ("tcp://127.0.0.1:70000", "port 70000 is not in 1-65535"),
        ("127.0.0.1:70000", "port 70000 is not in 1-65535"),
        ("tcp://127.0.0.1", "no HOST:PORT"),
        ("tcp://:8786", "no HOST:PORT"),
        ("127.0.0.1", "expected tcp://HOST:PORT or tls://HOST:PORT"),
    ],
)
def test_malformed_addresses_are_refused_before_any_connection(address, reason):
    message = assert_fails_fast(address, within_s=0.5)
    assert "expected tcp://HOST:PORT or tls://HOST:PORT" in message and reason in message


def test_client_errors_become_one_line(silent_port):
    """tls:// passes the TCP probe; Client then fails (no TLS configured): a TypeError inside dask."""
    address = f"tls://127.0.0.1:{silent_port}"
    assert "the Dask client failed: TypeError" in assert_fails_fast(address)


def test_real_scheduler_connects(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, processes=False, dashboard_address=None, protocol="tcp", host="127.0.0.1"
    ) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://")
        client = connect(address)
        try:
            assert client.submit(sum, [1, 2]).result(timeout=10) == 3
        finally:
            client.close()
        client = connect(address.removeprefix("tcp://"))  # bare HOST:PORT is tcp
        client.close()


def test_cli_silent_scheduler_exits_2_with_one_line(tmp_path, silent_port):
    study = tmp_path / "tiny.toml"
    study.write_text(STUDY)
    address = f"tcp://127.0.0.1:{silent_port}"
    cmd = [*TENDON, "study", "run", str(study), "--results", str(tmp_path / "results")]
    start = time.monotonic()
    try:
        proc = subprocess.run(
            [*cmd, "--backend", "dask", "--scheduler", address], capture_output=True, text=True, timeout=20
        )
    except subprocess.TimeoutExpired:
        pytest.fail("`tendon study run --backend dask` still running after 20 s")
    wall = time.monotonic() - start
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tendon study: error: ") and repr(address) in lines[0]
    assert wall < 10, f"took {wall:.1f} s"
