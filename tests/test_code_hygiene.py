"""No dead code creeps back: pyflakes finds no unused import, unused local or undefined name in the package,
the sweeps, the tests and the docs scripts (a line marked ``# noqa`` is an intended exception, e.g. an
import that only checks an optional dependency is installed)."""

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
FOLDERS = ("nasp_drake", "sensitivity", "tests", "docs", "tables")


def _messages():
    pyflakes_api = pytest.importorskip("pyflakes.api")
    from pyflakes import reporter as pyflakes_reporter

    found = []

    class Collect(pyflakes_reporter.Reporter):
        def __init__(self):
            super().__init__(None, None)

        def flake(self, message):
            line = Path(message.filename).read_text().splitlines()[message.lineno - 1]
            if "noqa" not in line:
                found.append(f"{Path(message.filename).relative_to(REPO)}:{message.lineno}: "
                             f"{message.message % message.message_args}")

        def syntaxError(self, filename, msg, lineno, offset, text):
            found.append(f"{filename}:{lineno}: syntax error {msg}")

        def unexpectedError(self, filename, msg):
            found.append(f"{filename}: {msg}")

    reporter = Collect()
    for folder in FOLDERS:
        for path in sorted((REPO / folder).rglob("*.py")):
            pyflakes_api.checkPath(str(path), reporter)
    return found


def test_pyflakes_finds_nothing():
    assert _messages() == []
