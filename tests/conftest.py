"""Test-suite settings shared by every test file.

``tests/`` is on sys.path (pytest's rootdir insertion), so tests import ``synthetic`` directly. Whole
ascents belong to the slow suite (``python -m pytest -q -m slow``); the command-line tests of
``simulate``, ``optimize`` and ``sensitivity.sweep`` fly short ascents through their ``--duration``.
"""
