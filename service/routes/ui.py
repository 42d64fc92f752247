"""The mission view: ``GET /`` is the page, ``/static/...`` its script and style sheet.

Everything the page loads comes from this server (the machines it runs on have no internet)."""

from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import FileResponse
from uavplan.service.errors import NotFound

STATIC = Path(__file__).resolve().parent.parent / "static"
NO_CACHE = {"Cache-Control": "no-cache"}  # a restarted server may serve a newer page

router = APIRouter(include_in_schema=False)


@router.api_route("/", methods=["GET", "HEAD"])
async def index() -> FileResponse:
    return FileResponse(STATIC / "index.html", headers=NO_CACHE)


@router.api_route("/static/{name:path}", methods=["GET", "HEAD"])
async def static_file(name: str) -> FileResponse:
    if any(c < " " or c == "\x7f" for c in name):  # a NUL would make the path an error
        raise NotFound("no such static file")
    path = (STATIC / name).resolve()
    if not path.is_relative_to(STATIC) or not path.is_file():
        raise NotFound(f"no static file {name!r}")
    return FileResponse(path, headers=NO_CACHE)
