"""``cablelink serve``: the REST API, the static pages and the 3D explorer in one command.

uvicorn owns the main thread and Ctrl-C; the viser scene runs in a child
process (server/scene_process.py) started and stopped by the app's lifespan,
so Ctrl-C (or SIGTERM, as ``docker stop`` sends) stops both.
"""
from __future__ import annotations

import sys

import socket


def add_arguments(p):
    """The options of ``cablelink serve`` (its one-line help is in server/cli.py)."""
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1; 0.0.0.0 in a container)")
    p.add_argument("--port", type=int, default=8000, help="HTTP port of the API and pages (default 8000)")
    p.add_argument("--viser-port", type=int, default=8080, help="port of the 3D explorer (default 8080)")
    p.add_argument("--max-viewers", type=int, default=None,
                   help="most browsers the 3D explorer serves at once (default 60); the next sees a 'full' message")
    p.add_argument("--teacher-code", default=None, metavar="CODE",
                   help="the code a browser gives to lead the class in the 3D explorer (default: six random "
                        "digits, printed at start)")
    p.add_argument("--log-level", default="info", choices=["critical", "error", "warning", "info", "debug"])
    p.set_defaults(run=run)


def port_free(host: str, port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


SWITCH_INTERVAL_S = 0.0005
#: a stop (Ctrl-C, SIGTERM) waits this long for requests in flight (an upload cut off half-way never ends)
GRACEFUL_SHUTDOWN_S = 10.0


def run(args) -> int:
    from ..cli import UsageError

    for flag, port in (("--port", args.port), ("--viser-port", args.viser_port)):
        if not 1 <= port <= 65535:
            raise UsageError(f"{flag}: must be from 1 to 65535, got {port}")
    if args.max_viewers is not None and args.max_viewers < 1:
        raise UsageError(f"--max-viewers: must be a whole number >= 1, got {args.max_viewers}")
    code = args.teacher_code
    if code is not None and (not code.strip() or len(code) > 64 or not code.isprintable()):
        raise UsageError("--teacher-code: must be 1 to 64 printable characters")
    if args.port == args.viser_port:
        raise UsageError("--port and --viser-port must differ")
    for flag, port in (("--port", args.port), ("--viser-port", args.viser_port)):
        if not port_free(args.host, port):
            raise UsageError(f"{flag}: port {port} on {args.host} is already in use (choose another with {flag})")

    import uvicorn

    from ..app import create_app
    from ..memory import return_memory_to_os

    # The interpreter lock passes between threads every 5 ms by default: a 1 ms frequency query then
    # waits whole intervals behind other requests' threads. A shorter interval keeps its p99 low.
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    return_memory_to_os()
    from ..teacher_code import new_teacher_code

    code = code.strip() if code is not None else new_teacher_code()
    app = create_app(viser_host=args.host, viser_port=args.viser_port, max_viewers=args.max_viewers,
                     teacher_code=code)
    shown = "127.0.0.1" if args.host == "0.0.0.0" else args.host
    print(f"cablelink: API and pages on http://{shown}:{args.port}/ (OpenAPI at /docs), "
          f"3D explorer on http://{shown}:{args.viser_port}/", flush=True)
    print(f"cablelink: teacher code {code} (the Class tab of the 3D explorer; set it with --teacher-code)", flush=True)
    uvicorn.run(app, host=args.host, port=args.port, log_level=args.log_level,
                timeout_graceful_shutdown=GRACEFUL_SHUTDOWN_S)
    return 0
