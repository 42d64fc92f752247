"""Every error answer is made here: bad input is 4xx naming the field, never a 500."""

from __future__ import annotations

import logging
import re

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.requests import ClientDisconnect
from uavplan.planner.errors import UserError
from uavplan.service.pool import PoolFull, TaskCancelled, WorkerLost

log = logging.getLogger("uavplan.service")

# "start.x: 2000 is outside ..." -> the field path a model-level check names at its message's head
_FIELD_PREFIX = re.compile(r"^([A-Za-z_][\w]*(?:\.[\w]+)*): (.+)$", re.DOTALL)


class NotFound(Exception):
    pass


class BodyTooLarge(Exception):
    def __init__(self, limit: int):
        super().__init__(f"request body is larger than the limit of {limit} bytes")


class UnsupportedMediaType(Exception):
    def __init__(self, media: str):
        got = f"Content-Type {media!r}" if media else "no Content-Type"
        super().__init__(f"the body must be JSON, sent as Content-Type application/json ({got})")


class BodyTimeout(Exception):
    def __init__(self, timeout_s: float):
        super().__init__(
            f"the request body did not arrive within {timeout_s:g} s (UAVPLAN_BODY_TIMEOUT_S)"
        )


class RequestTimeout(Exception):
    pass


CLOSE = {"Connection": "close"}  # the rest of an unread body is not worth reading


def field_errors(errors, prefix: tuple = ()) -> list[dict]:
    """pydantic-style errors -> ``[{"loc", "msg", "type"}]``, JSON-safe (no echoed input: it
    may hold NaN), with a model-level message's leading field path moved into ``loc``."""
    out = []
    for e in errors:
        loc = [*prefix, *e.get("loc", ())]
        msg = str(e.get("msg", "invalid")).removeprefix("Value error, ")
        kind = str(e.get("type", "value_error"))
        if kind == "value_error" and (m := _FIELD_PREFIX.match(msg)):
            loc += m.group(1).split(".")
            msg = m.group(2)
        out.append(
            {"loc": [p if isinstance(p, int) else str(p) for p in loc], "msg": msg, "type": kind}
        )
    return out


MAX_ERRORS = 20  # a terrain grid of strings gave one error per cell: a body of 718 KB


def validation_response(errors: list[dict]) -> JSONResponse:
    if len(errors) > MAX_ERRORS:
        more = {"loc": ["body"], "msg": f"and {len(errors) - MAX_ERRORS} more errors"}
        errors = [*errors[:MAX_ERRORS], more | {"type": "too_many_errors"}]
    return JSONResponse({"detail": errors}, status_code=422)


def plan_error(err: Exception | str) -> RequestValidationError:
    """A UserError about a plan document's own fields (its control points), located under the
    request's ``plan``."""
    return RequestValidationError(field_errors([{"msg": str(err)}], ("body", "plan")))


def user_error(message: str, loc: tuple = ("body",)) -> RequestValidationError:
    return RequestValidationError([{"loc": loc, "msg": message, "type": "value_error"}])


def message(status: int, detail: str, headers: dict | None = None) -> JSONResponse:
    return JSONResponse({"detail": detail}, status_code=status, headers=headers)


def install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(RequestValidationError)
    async def _invalid(_: Request, exc: RequestValidationError):
        return validation_response(field_errors(exc.errors()))

    @app.exception_handler(UserError)
    async def _user(_: Request, exc: UserError):
        return validation_response(field_errors([{"msg": str(exc)}], ("body",)))

    @app.exception_handler(PoolFull)
    async def _full(_: Request, exc: PoolFull):
        return message(429, str(exc), {"Retry-After": str(exc.retry_after_s)})

    @app.exception_handler(RequestTimeout)
    async def _timeout(_: Request, exc: RequestTimeout):
        return message(504, str(exc))

    @app.exception_handler(WorkerLost)
    async def _lost(_: Request, exc: WorkerLost):
        return message(503, str(exc))

    @app.exception_handler(TaskCancelled)
    async def _cancelled(_: Request, exc: TaskCancelled):
        return message(503, "the task was cancelled (the server is shutting down?)")

    @app.exception_handler(NotFound)
    async def _missing(_: Request, exc: NotFound):
        return message(404, str(exc))

    @app.exception_handler(BodyTooLarge)
    async def _too_large(_: Request, exc: BodyTooLarge):
        return message(413, str(exc), CLOSE)

    @app.exception_handler(UnsupportedMediaType)
    async def _not_json(_: Request, exc: UnsupportedMediaType):
        return message(415, str(exc), CLOSE)

    @app.exception_handler(BodyTimeout)
    async def _slow_body(request: Request, exc: BodyTimeout):
        log.info("%s: %s; answered 408", _peer(request), exc)
        return message(408, str(exc), CLOSE)

    @app.exception_handler(ClientDisconnect)
    async def _hung_up(request: Request, exc: ClientDisconnect):
        log.info("%s hung up during %s %s", _peer(request), request.method, request.url.path)
        return Response(status_code=499)  # nobody receives it; nginx's "client closed request"

    @app.exception_handler(Exception)
    async def _bug(_: Request, exc: Exception):
        log.exception("internal error", exc_info=exc)
        return message(500, f"internal error: {type(exc).__name__}")

    @app.exception_handler(StarletteHTTPException)
    async def _http(_: Request, exc: StarletteHTTPException):
        return message(exc.status_code, str(exc.detail), getattr(exc, "headers", None))


def _peer(request: Request) -> str:
    client = request.client
    return f"{client.host}:{client.port}" if client else "client"
