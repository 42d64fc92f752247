"""The OpenAPI document speaks for itself: Markdown, no reStructuredText roles, no contract
file a reader of the API does not have."""

import json
import re

from uavplan.service.app import create_app
from uavplan.service.settings import Settings


def descriptions(node):
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, value in items:
        if key == "description" and isinstance(value, str):
            yield value
        elif isinstance(value, dict | list):
            yield from descriptions(value)


def test_descriptions_are_markdown_in_the_projects_words():
    doc = create_app(Settings()).openapi()
    texts = list(descriptions(doc))
    assert len(texts) > 20
    for text in texts:
        assert "``" not in text and not re.search(r":(mod|class|func|data):`", text), text
        assert "DESIGN.md" not in text and "../shared" not in text, text
    assert "`POST /plan`" in json.dumps(doc)
