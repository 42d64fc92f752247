"""ASGI middleware that answers before any route runs: the API key and the body size limit."""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import logging
import re

from starlette.responses import Response
from uavplan.service.errors import CLOSE, BodyTimeout, BodyTooLarge, message

log = logging.getLogger("uavplan.service")

# /health for load balancers; the page and its assets hold no data (their API calls need the key)
OPEN_PATHS = frozenset({"/health", "/"})
OPEN_PREFIX = "/static/"


class ApiKeyMiddleware:
    """With a key set, every path but /health and the page needs ``Authorization: Bearer <key>``."""

    def __init__(self, app, api_key: str):
        self.app = app
        self.key = api_key.encode()

    def _authorised(self, header: bytes) -> bool:
        scheme, _, token = header.partition(b" ")
        return scheme.lower() == b"bearer" and hmac.compare_digest(token.strip(), self.key)

    async def __call__(self, scope, receive, send):
        path = scope.get("path", "")
        if scope["type"] == "http" and not (path in OPEN_PATHS or path.startswith(OPEN_PREFIX)):
            if not self._authorised(dict(scope["headers"]).get(b"authorization", b"")):
                response = message(
                    401,
                    "missing or wrong API key: send 'Authorization: Bearer <key>'",
                    {"WWW-Authenticate": "Bearer"},
                )
                return await response(scope, receive, send)
        return await self.app(scope, receive, send)


class BodyGuardMiddleware:
    """Refuse a body over ``limit`` bytes (at once by Content-Length, else while it streams
    in) or one that has not all arrived ``timeout_s`` after the request began."""

    def __init__(self, app, limit: int, timeout_s: float):
        self.app = app
        self.limit = limit
        self.timeout_s = timeout_s

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        length = dict(scope["headers"]).get(b"content-length")
        if length is not None and (not length.isdigit() or int(length) > self.limit):
            return await message(413, str(BodyTooLarge(self.limit)), CLOSE)(scope, receive, send)
        received, complete = 0, False
        deadline = asyncio.get_running_loop().time() + self.timeout_s

        async def guarded_receive():
            nonlocal received, complete
            if complete:  # after the body only a disconnect can come: no deadline for that
                return await receive()
            try:
                async with asyncio.timeout_at(deadline):
                    msg = await receive()
            except TimeoutError:
                raise BodyTimeout(self.timeout_s) from None
            if msg["type"] == "http.request":
                received += len(msg.get("body", b""))
                if received > self.limit:
                    raise BodyTooLarge(self.limit)
                complete = not msg.get("more_body", False)
            return msg

        return await self.app(scope, guarded_receive, send)


class MethodsMiddleware:
    """OPTIONS and HEAD as HTTP says (RFC 9110 9.3.2, 9.3.7) on the API's paths: OPTIONS
    answers 204 with ``Allow`` naming every method the path has (FastAPI's own 405 names
    only the first route's); HEAD is GET without the body; a method the path lacks is 405
    with the complete ``Allow``. The paths and methods are the OpenAPI document's."""

    def __init__(self, app, openapi):
        self.app = app
        self.openapi = openapi
        self._paths: list[tuple[re.Pattern, set[str]]] | None = None

    def allowed(self, path: str) -> set[str]:
        if self._paths is None:
            self._paths = [
                (re.compile("^" + re.sub(r"\{[^/}]+\}", "[^/]+", template) + "$"), set(ops))
                for template, ops in self.openapi()["paths"].items()
            ]
        for pattern, ops in self._paths:
            if pattern.match(path):
                methods = {m.upper() for m in ops} | {"OPTIONS"}
                return methods | {"HEAD"} if "GET" in methods else methods
        return set()

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        method, allowed = scope["method"], self.allowed(scope["path"])
        if not allowed or (method in allowed and method not in ("OPTIONS", "HEAD")):
            return await self.app(scope, receive, send)  # other paths: as Starlette does
        allow = {"Allow": ", ".join(sorted(allowed))}
        if method == "OPTIONS":
            return await Response(status_code=204, headers=allow)(scope, receive, send)
        if method != "HEAD":
            detail = f"{method} is not allowed here; allowed: {allow['Allow']}"
            return await message(405, detail, allow)(scope, receive, send)

        async def no_body(msg):
            if msg["type"] == "http.response.body":
                msg = {**msg, "body": b""}
            await send(msg)

        return await self.app({**scope, "method": "GET"}, receive, no_body)


class ShutdownMiddleware:
    """A request still running when the graceful shutdown window ends is cancelled by
    uvicorn; it answers 503 (when nothing was sent yet) instead of dying with a traceback."""

    def __init__(self, app):
        self.app = app

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        started = False

        async def tracking_send(msg):
            nonlocal started
            started = started or msg["type"] == "http.response.start"
            await send(msg)

        try:
            await self.app(scope, receive, tracking_send)
        except asyncio.CancelledError:
            log.info("%s %s cut off by the shutdown", scope["method"], scope["path"])
            if not started:
                headers = {"Retry-After": "5", **CLOSE}
                answer = message(503, "the server is shutting down; retry", headers)
                with contextlib.suppress(Exception):
                    await answer(scope, receive, send)
