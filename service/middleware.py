"""ASGI middleware that answers before any route runs: the API key and the body size limit."""

from __future__ import annotations

import asyncio
import hmac

from starlette.responses import Response
from starlette.routing import Match

from service.errors import CLOSE, BodyTimeout, BodyTooLarge, message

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
    """OPTIONS and HEAD as HTTP says (RFC 9110 9.3.2, 9.3.7): OPTIONS on a route answers 204
    with ``Allow`` naming every method of every route at that path; HEAD is GET without the
    body; a method a path does not have is 405 with the same complete ``Allow``."""

    def __init__(self, app, router):
        self.app = app
        self.router = router

    def allowed(self, scope) -> set[str]:
        methods: set[str] = set()
        probe = {**scope, "method": "GET"}
        for route in self.router.routes:
            route_methods = getattr(route, "methods", None)
            if route_methods and route.matches(probe)[0] != Match.NONE:
                methods |= route_methods
        if "GET" in methods:
            methods.add("HEAD")
        return methods | {"OPTIONS"} if methods else methods

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        method, allowed = scope["method"], self.allowed(scope)
        if not allowed or (method in allowed and method not in ("OPTIONS", "HEAD")):
            return await self.app(scope, receive, send)  # unknown paths: 404 as usual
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
