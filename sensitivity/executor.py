"""The sweeps' executor: the one executor abstraction of nasp_drake (nasp_drake.executor), re-exported."""

from nasp_drake.executor import DaskExecutor, LocalExecutor, make_executor  # noqa: F401

__all__ = ["DaskExecutor", "LocalExecutor", "make_executor"]
