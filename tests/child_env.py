"""The environment a child ``pytest`` starts with: the user's, not the running worker's."""

import os

# pytest-xdist exports these into each worker's environment (PYTEST_XDIST_WORKER, ...), and pytest
# exports PYTEST_CURRENT_TEST; a child pytest that inherits them believes it is a worker itself
# (pytest-benchmark then turns itself off and refuses --benchmark-only).
_RUN_VARIABLES = ("PYTEST_XDIST_", "PYTEST_CURRENT_TEST")


def user_environment(**overrides: str) -> dict[str, str]:
    """``os.environ`` without the running pytest's own variables, with ``overrides`` applied."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(_RUN_VARIABLES)}
    env.update(overrides)
    return env
