"""Test-suite settings shared by every test file.

``tests/`` is on sys.path (pytest's rootdir insertion), so tests import ``synthetic`` directly.

Whole ascents belong to the slow suite (``python -m pytest -q -m slow``). The tests below fly the
default 4000 s scenario on the synthetic tables because their command lines (optimize, the
sensitivity sweep) have no duration setting yet; they are moved to the slow suite here, by name,
until those commands get one and the tests use it (issue 15). Remove a name once its test is short.
"""

import pytest

WHOLE_ASCENTS_UNTIL_THE_CLI_HAS_A_DURATION = {
    "test_sensitivity.py::test_monte_carlo_with_sobol_indices",
}


def pytest_collection_modifyitems(config, items):
    for item in items:
        file_and_name = f"{item.path.name}::{item.originalname}"
        if file_and_name in WHOLE_ASCENTS_UNTIL_THE_CLI_HAS_A_DURATION:
            item.add_marker(pytest.mark.slow)
