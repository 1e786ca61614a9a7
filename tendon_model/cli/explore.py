"""``tendon explore``: serve the interactive explorer (:mod:`tendon_model.explorer`) on a local port.

The gripper file and the results folder are read, and the port checked, before Panel is imported
or the server starts, so bad input is one line and exit status 2 like every other command. Panel
is imported inside the command only: ``tendon --help`` does not load it.
"""

from __future__ import annotations

import argparse
import socket
import sys

from ..errors import CommandError
from .args import int_at_least

__all__ = ["register", "free_port", "port_is_free"]

LOOPBACK = "127.0.0.1"


def free_port(host: str = LOOPBACK) -> int:
    """A port free on ``host`` now (the system's choice)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def port_is_free(host: str, port: int) -> bool:
    """Whether a server could bind ``host:port`` now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        # as tornado binds: a port left in TIME_WAIT by an instance just stopped is free
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


def register(sub) -> None:
    p = sub.add_parser(
        "explore",
        help="Explore a gripper in the browser: sliders, the tendon to scale, FTE and its surface live",
        description=(
            "Serve a local web app (Panel on Bokeh) for one gripper: a slider per design variable and per "
            "joint angle; the finger and its tendon to scale (touched and untouched elements, contact "
            "margins, wrap angles on hover); the FTE at the configuration, the worst and mean FTE over the "
            "stroke and the smallest contact margin, each element's wrap and efficiency; the FTE and the "
            "contact margin over the stroke as heat maps. With --results: the stored studies' best designs "
            "and Pareto fronts; clicking a row or a point loads its design. Downloads: the design as a "
            "gripper TOML and a CSV of coordinates. Binds 127.0.0.1 unless --host is given. Ctrl-C stops it."
        ),
    )
    p.add_argument("--gripper", default=None, help="shipped gripper or gripper file (default: paper, or the studies')")
    p.add_argument("--results", default=None, help="results folder whose stored studies to show (optional)")
    p.add_argument("--port", type=int_at_least(1), default=None, help="port (default: a free one)")
    p.add_argument("--host", default=None, help=f"address to bind (default {LOOPBACK}; anything else warns)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser; just print the URL")
    p.set_defaults(func=_cmd_explore)


def _cmd_explore(args: argparse.Namespace) -> int:
    from ..explorer.state import prepare
    from .model import gripper_argument

    gripper = gripper_argument(args.gripper) if args.gripper is not None else None
    explorer, stored = prepare(gripper, args.results)  # ResultsError: one line, exit 2
    host = args.host or LOOPBACK
    if args.port is not None and args.port > 65535:
        raise CommandError(f"--port {args.port}: expected a port number from 1 to 65535")
    try:
        port = args.port if args.port is not None else free_port(host)
    except OSError as exc:
        raise CommandError(f"--host {host!r}: cannot bind it ({exc.strerror or exc})") from None
    if not port_is_free(host, port):
        raise CommandError(f"port {port} on {host} is taken (another tendon explore?); choose another with --port")
    if args.host is not None and host not in (LOOPBACK, "localhost"):
        print(
            f"tendon explore: warning: serving on {host}: anyone who can reach this address can use the app",
            file=sys.stderr,
        )
    for note in stored.notes if stored else ():
        print(f"tendon explore: note: {note}", file=sys.stderr)

    from ..explorer.app import serve

    origins = ["*"] if args.host is not None and host not in (LOOPBACK, "localhost") else None
    try:
        server = serve(explorer, stored, host, port, origins=origins)
    except OSError as exc:  # lost a race for the port
        raise CommandError(
            f"port {port} on {host} is taken ({exc.strerror or exc}); choose another with --port"
        ) from None
    url = f"http://{'127.0.0.1' if host in ('0.0.0.0', '') else host}:{port}/"
    print(f"tendon explore: serving gripper {explorer.gripper.name!r} at {url} (Ctrl-C stops it)", flush=True)
    server.start()
    if not args.no_browser:
        import webbrowser

        server.io_loop.add_callback(lambda: webbrowser.open(url))
    try:
        server.io_loop.start()
    finally:
        server.stop()
    return 0
