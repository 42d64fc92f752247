"""``uavplan serve``: the service under uvicorn."""

from __future__ import annotations

import argparse
import copy
import socket

from pydantic import ValidationError
from uavplan.planner.errors import UserError
from uavplan.service.settings import Settings


def serve_command(args: argparse.Namespace) -> int:
    import uvicorn
    from uavplan.service.app import create_app
    from uavplan.service.memory import return_freed_memory
    from uavplan.service.protocol import protocol_class

    try:
        settings = Settings()
    except ValidationError as err:
        problems = "; ".join(
            f"UAVPLAN_{'_'.join(map(str, e['loc'])).upper()}: "
            + e["msg"].removeprefix("Value error, ")
            for e in err.errors()
        )
        raise UserError(f"settings: {problems}") from None
    if not 0 < args.port < 65536:
        raise UserError(f"--port: {args.port} is not a TCP port")
    _check_listenable(args.host, args.port)
    return_freed_memory()
    log_config = copy.deepcopy(uvicorn.config.LOGGING_CONFIG)  # and the service's own lines
    log_config["loggers"]["uavplan"] = {
        "handlers": ["default"],
        "level": "INFO",
        "propagate": False,
    }
    uvicorn.run(
        create_app(settings),
        log_config=log_config,
        host=args.host,
        port=args.port,
        log_level="info",
        http=protocol_class(settings.header_timeout_s),
        timeout_graceful_shutdown=settings.shutdown_timeout_s,
    )
    return 0


def _check_listenable(host: str, port: int) -> None:
    """Bind ``host:port`` once before uvicorn does: a port in use or a host that is not this
    machine's is bad input (exit 2, one line), where uvicorn would log a traceback-free error
    and exit 3 after its start-up lines."""
    try:
        family, kind, _, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
    except (socket.gaierror, UnicodeError) as err:
        raise UserError(f"--host: {host!r} is not an address ({err})") from None
    with socket.socket(family, kind) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as uvicorn binds
        try:
            probe.bind(address)
        except OSError as err:
            raise UserError(f"--port: cannot listen on {host}:{port} ({err.strerror})") from None
