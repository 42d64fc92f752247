"""The planner's fixtures serve the mission tests too."""

from tests.planner.conftest import paper_dict  # noqa: F401
