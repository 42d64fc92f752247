"""Reading the project's JSON documents from files: one line naming the problem when the file
is unreadable, not text, not JSON, or another kind of document than the one asked for."""

from __future__ import annotations

import json
from pathlib import Path

from uavplan.planner.errors import UserError

# keys that only each kind of document has at its top level
_MARKS = {
    "scenario": {"bounds", "start", "goal", "uav"},
    "plan": {"scenario", "control_points", "path"},
    "report": {"aircraft", "flyable", "track"},
}


def document_kind(doc: object) -> str | None:
    """``"scenario"``, ``"plan"`` or ``"report"`` when the document has that kind's keys."""
    if not isinstance(doc, dict):
        return None
    for kind, keys in _MARKS.items():
        if keys <= doc.keys():
            return kind
    return None


class _DuplicateKey(ValueError):
    pass


def _refuse_duplicates(pairs: list[tuple[str, object]]) -> dict:
    """JSON allows a key twice and keeps the last; a planner must not guess which was meant."""
    doc = dict(pairs)
    if len(doc) != len(pairs):
        seen = set()
        twice = next(k for k, _ in pairs if k in seen or seen.add(k))
        raise _DuplicateKey(repr(twice))
    return doc


def read_json(path: str | Path, kind: str) -> str:
    """The text of a JSON file holding a document of ``kind``; the caller validates it."""
    try:
        raw = Path(path).read_bytes()
    except OSError as err:
        raise UserError(f"{kind}: cannot read {str(path)!r} ({err.strerror})") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise UserError(f"{kind}: {str(path)!r} is not a JSON text file") from None
    try:
        doc = json.loads(text, object_pairs_hook=_refuse_duplicates)
    except json.JSONDecodeError as err:
        raise UserError(f"{kind}: {str(path)!r} is not valid JSON: {err}") from None
    except _DuplicateKey as err:
        raise UserError(f"{kind}: {str(path)!r} gives the key {err} twice in one object") from None
    found = document_kind(doc)
    if found is not None and found != kind:
        raise UserError(f"{kind}: {str(path)!r} is a {found}, not a {kind}")
    return text
