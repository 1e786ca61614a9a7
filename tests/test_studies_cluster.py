"""Connecting to a Dask scheduler: every bad endpoint fails within seconds with one line.

The endpoints that used to hang are tried in a subprocess with a timeout of our own, so a
regression fails the test instead of stalling the suite; that also checks that the process
can exit at once after the failure (no thread or event loop left holding it).
"""

from __future__ import annotations

import http.server
import os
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


def connect_in_subprocess(address: str, timeout_s: float, limit_s: float = 60) -> tuple[float, str]:
    """(seconds ``connect`` took inside the process, its one line of output).

    The time is measured in the child around ``connect`` alone, so the imports of a loaded
    machine do not count; ``limit_s`` only guards against a process that never exits (a hang,
    which is what these tests are about, is not a matter of seconds).
    """
    try:
        proc = subprocess.run(
            [sys.executable, "-c", CONNECT, address, str(timeout_s)], capture_output=True, text=True, timeout=limit_s
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"connect({address!r}) still running after {limit_s} s")
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1, proc.stdout
    seconds, _, line = lines[0].partition(" ")
    return float(seconds), line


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
    seconds, line = connect_in_subprocess(address, timeout_s=3)  # probe waits 1 s
    assert repr(address) in line and "no Dask handshake within 1 s" in line
    assert seconds < 3 + 2, f"connect took {seconds:.1f} s: more than its 3 s timeout allows"


def test_http_server_is_not_a_scheduler(http_port):
    address = f"tcp://127.0.0.1:{http_port}"
    seconds, line = connect_in_subprocess(address, timeout_s=3)
    assert repr(address) in line and "not a Dask scheduler" in line and "MemoryError" not in line
    assert seconds < 3 + 2, f"connect took {seconds:.1f} s: more than its 3 s timeout allows"


def test_handshake_then_silence_is_cut_by_the_overall_deadline(tcp_server):
    """A peer that passes the probe (a valid handshake frame) but then never answers: the
    Client itself would wait; the deadline stops it and the process still exits at once."""
    msgpack = pytest.importorskip("msgpack")  # what a scheduler's handshake frame holds
    body = msgpack.packb({"compression": None, "python": list(sys.version_info[:3]), "pickle-protocol": 5})
    port = tcp_server(struct.pack("QQQ", 16 + len(body), 1, len(body)) + body)
    address = f"tcp://127.0.0.1:{port}"
    seconds, line = connect_in_subprocess(address, timeout_s=2)
    assert repr(address) in line and "the Dask client did not connect within 2 s" in line
    assert seconds < 2 + 2, f"connect took {seconds:.1f} s: more than its 2 s timeout allows"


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


def test_connect_leaves_no_default_client():
    """connect() makes its Client with set_as_default=False: nothing else in the process picks it up."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, processes=False, dashboard_address=None, protocol="tcp", host="127.0.0.1"
    ) as cluster:
        client = connect(cluster.scheduler_address)
        try:
            with pytest.raises(ValueError, match="No clients found"):
                distributed.default_client()
            assert client.submit(sum, [1, 2]).result(timeout=10) == 3
        finally:
            client.close()


# Client alone on a silent port, in a fresh interpreter: "SECONDS EXCEPTION-TYPE" when it gives up
BARE_CLIENT = """
import sys, time
from distributed import Client
start = time.monotonic()
try:
    Client(sys.argv[1], timeout=float(sys.argv[2]), set_as_default=False)
except Exception as exc:
    print(f"{time.monotonic() - start:.2f} {type(exc).__name__}", flush=True)
"""


def test_the_handshake_probe_is_still_needed(silent_port):
    """Why connect() reads the peer's first bytes instead of only checking that the port accepts TCP:
    distributed's Client does not tell a silent non-scheduler from a slow scheduler: it waits out its
    whole timeout, or (this version) hangs past it. If this fails (Client gives up early on its own),
    the frame-header check in cluster._probe may be reduced to a TCP connect, keeping the messages
    tested above."""
    proc = subprocess.Popen(
        [sys.executable, "-c", BARE_CLIENT, f"tcp://127.0.0.1:{silent_port}", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        out, _ = proc.communicate(timeout=6)
    except subprocess.TimeoutExpired:  # still waiting 3 times its timeout after it was started
        proc.kill()
        proc.communicate()
        return
    seconds = float(out.split()[0])
    assert seconds >= 1.9, f"Client alone gave up on a silent port after {seconds} s: {out}"


def test_cli_silent_scheduler_exits_2_with_one_line(tmp_path, silent_port):
    study = tmp_path / "tiny.toml"
    study.write_text(STUDY)
    address = f"tcp://127.0.0.1:{silent_port}"
    cmd = [*TENDON, "study", "run", str(study), "--results", str(tmp_path / "results")]

    def run(scheduler):
        start = time.monotonic()
        try:
            proc = subprocess.run(
                [*cmd, "--backend", "dask", "--scheduler", scheduler], capture_output=True, text=True, timeout=120
            )
        except subprocess.TimeoutExpired:
            pytest.fail(f"`tendon study run --backend dask --scheduler {scheduler}` still running after 120 s")
        return proc, time.monotonic() - start

    # The peer: the same command against a closed port, refused at once; both pay the same
    # start-up on this machine, so only the wait on the silent port differs.
    refused, refused_s = run(f"tcp://127.0.0.1:{closed_port()}")
    assert refused.returncode == 2, refused.stderr
    proc, wall = run(address)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tendon study: error: ") and repr(address) in lines[0]
    # the probe waits min(5 s, timeout / 3) on a silent port, then gives up: never Dask's own
    # 15-30 s waits; 3 s of slack for two processes' start-up differing on a loaded machine
    assert wall < refused_s + 5 + 3, f"took {wall:.1f} s, against {refused_s:.1f} s for a refused port"


# reliability issue, items 8 and 9: a cluster lost during a run stops it with one line,
# keeping the finished parts; a rerun resumes to the rows of an uninterrupted run
DASK = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
WORKER = [sys.executable, "-m", "distributed.cli.dask_worker"]
# two quick tasks, then two that take seconds each: the cluster is lost during the third
LOSABLE = """
name = "losable"
budget = 300
[seeds]
root = 3
count = 2
[[run]]
algorithm = "slsqp"
[[run]]
algorithm = "ga"
budget = 30000
options = { pop_size = 20 }
"""
NO_WORKERS_S = 2.0  # the timeout the tests give: long enough to be seen, short for the suite


def poll(condition, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"{what} not within {timeout_s} s")
        time.sleep(0.05)


@pytest.fixture
def scheduler(tmp_path):
    """``(address, processes)``: a `dask scheduler` on loopback in a subprocess; ``start_worker()``
    adds a `dask worker` (no nanny, so that killing it loses it)."""
    pytest.importorskip("distributed")
    port = closed_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = {}
    log = (tmp_path / "scheduler.log").open("w")
    procs["scheduler"] = subprocess.Popen(
        [*DASK, "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"], stdout=log, stderr=log
    )

    def answers() -> bool:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return True
        except OSError:
            return False

    poll(answers, 30, "the scheduler")

    def start_worker():
        procs["worker"] = subprocess.Popen(
            [*WORKER, address, "--nthreads", "1", "--no-nanny", "--no-dashboard"],
            stdout=log,
            stderr=log,
        )

    yield address, procs, start_worker
    for proc in procs.values():
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=10)
    log.close()


@pytest.fixture(scope="module")
def losable_reference(tmp_path_factory):
    from tendon_model.specs.study import load_study
    from tendon_model.studies.runner import run_study

    folder = tmp_path_factory.mktemp("losable")
    path = folder / "losable.toml"
    path.write_text(LOSABLE)
    run_study(load_study(path), folder / "r", jobs=2, progress=False)
    return path, tables(folder / "r" / "losable")


def tables(out):
    import pandas as pd

    frames = {t: pd.read_parquet(out / f"{t}.parquet") for t in ("runs", "generations")}
    frames["runs"] = frames["runs"].drop(columns="wall_time_s")
    return frames


def lose_cluster_mid_run(tmp_path, scheduler, what: str) -> tuple[subprocess.CompletedProcess, int, float]:
    """Run LOSABLE on the cluster, kill its worker or its scheduler once two parts are written:
    (the finished process, parts kept, seconds from the kill to the exit)."""
    address, procs, start_worker = scheduler
    start_worker()
    study = tmp_path / "losable.toml"
    study.write_text(LOSABLE)
    parts = tmp_path / "r" / "losable" / "parts"
    cmd = [*TENDON, "study", "run", str(study), "--results", str(tmp_path / "r"), "--backend", "dask"]
    cmd += ["--scheduler", address, "--jobs", "1", "--no-workers-timeout", str(NO_WORKERS_S)]
    run = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    poll(lambda: len(list(parts.glob("*.parquet"))) >= 2 or run.poll() is not None, 60, "two parts")
    procs[what].kill()
    killed = time.monotonic()
    try:
        out, err = run.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        run.kill()
        pytest.fail(f"`tendon study run` still running 60 s after its {what} was killed")
    n_kept = len(list(parts.glob("*.parquet")))
    assert 2 <= n_kept < 4, "the study finished before its cluster could be lost"
    return subprocess.CompletedProcess(cmd, run.returncode, out, err), n_kept, time.monotonic() - killed


def resume_equals_reference(tmp_path, losable_reference, n_kept: int) -> None:
    from tendon_model.specs.study import load_study
    from tendon_model.studies.runner import run_study

    _, ref = losable_reference
    summary = run_study(load_study(tmp_path / "losable.toml"), tmp_path / "r", jobs=2, progress=False)
    assert summary.n_skipped == n_kept and summary.n_run == 4 - n_kept
    import pandas as pd

    for name, frame in tables(tmp_path / "r" / "losable").items():
        pd.testing.assert_frame_equal(frame, ref[name], check_exact=True)


@pytest.mark.slow  # waits out the lost-worker timeout (about 18 s): make test-all
def test_all_workers_lost_stops_after_the_timeout_with_one_line(tmp_path, scheduler, losable_reference):
    proc, n_kept, after_s = lose_cluster_mid_run(tmp_path, scheduler, "worker")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    errors = [line for line in proc.stderr.splitlines() if "error:" in line]
    assert len(errors) == 1 and len(proc.stderr.strip().splitlines()) == 2, proc.stderr  # the note, the error
    assert f"has had no workers for {NO_WORKERS_S:g} s" in errors[0] and "--no-workers-timeout" in errors[0]
    assert f"{n_kept} of 4 tasks done and kept" in errors[0] and "run again to resume" in errors[0]
    assert "parallel_config" not in proc.stderr
    assert NO_WORKERS_S <= after_s < NO_WORKERS_S + 15, f"stopped {after_s:.1f} s after the last worker died"
    resume_equals_reference(tmp_path, losable_reference, n_kept)


def test_scheduler_lost_stops_at_once_with_one_line(tmp_path, scheduler, losable_reference):
    proc, n_kept, after_s = lose_cluster_mid_run(tmp_path, scheduler, "scheduler")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "lost the connection to the Dask scheduler" in lines[0], proc.stderr
    assert f"{n_kept} of 4 tasks done and kept" in lines[0] and "run again to resume" in lines[0]
    assert after_s < 15, f"stopped {after_s:.1f} s after the scheduler died"
    resume_equals_reference(tmp_path, losable_reference, n_kept)


def test_no_workers_from_the_start_names_the_cli_options(tmp_path, scheduler):
    """No worker ever: the timeout from $TENDON_NO_WORKERS_TIMEOUT, a message for the
    command line (not joblib's `parallel_config(...)` advice)."""
    address, _, _ = scheduler
    study = tmp_path / "tiny.toml"
    study.write_text(STUDY)
    cmd = [*TENDON, "study", "run", str(study), "--results", str(tmp_path / "r"), "--backend", "dask"]
    env = {**os.environ, "TENDON_NO_WORKERS_TIMEOUT": "1"}
    proc = subprocess.run([*cmd, "--scheduler", address], capture_output=True, text=True, timeout=60, env=env)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert "has had no workers for 1 s" in last and f"dask worker {address}" in last and "--no-workers-timeout" in last
    assert "parallel_config" not in proc.stderr
    env["TENDON_NO_WORKERS_TIMEOUT"] = "soon"
    proc = subprocess.run([*cmd, "--scheduler", address], capture_output=True, text=True, timeout=60, env=env)
    assert proc.returncode == 2 and "$TENDON_NO_WORKERS_TIMEOUT" in proc.stderr and "'soon'" in proc.stderr


def test_no_workers_timeout_inf_waits_for_a_worker_with_a_note(tmp_path, scheduler):
    address, _, start_worker = scheduler
    study = tmp_path / "tiny.toml"
    study.write_text(STUDY)
    cmd = [*TENDON, "study", "run", str(study), "--results", str(tmp_path / "r"), "--backend", "dask"]
    cmd += ["--scheduler", address, "--no-workers-timeout", "inf"]
    err_path = tmp_path / "err.txt"
    with err_path.open("w") as err:
        run = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=err, text=True)
        poll(lambda: "has no workers; waiting" in err_path.read_text(), 30, "the note that it waits")
        time.sleep(NO_WORKERS_S)  # longer than the other tests' timeout: still waiting
        assert run.poll() is None, err_path.read_text()
        start_worker()
        out, _ = run.communicate(timeout=60)
    assert run.returncode == 0, err_path.read_text()
    assert "1 task (1 run" in out and "worker(s) again" in err_path.read_text()
