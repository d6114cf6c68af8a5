"""Named vector layouts: the slots of a float vector with name, size, unit and meaning, in one place.

The compiled kernels index vectors through integer offsets (module constants that numba folds); a
:class:`VectorLayout` gives those offsets from its slot list, so a layout is written once and documented where
it is defined (the plant's vectors: nasp_drake.model.vehicle.layout; the G&C vectors: nasp_drake.gnc.layout).
"""

from __future__ import annotations

from typing import NamedTuple


class Slot(NamedTuple):
    name: str  #: column-style name (unit suffix where it has one)
    size: int  #: number of floats
    unit: str  #: SI unit, "-" for dimensionless
    meaning: str  #: what it is, with its equation or source


class VectorLayout:
    """Consecutive slots of a float vector: ``offsets`` (one per slot, in order) and ``size``."""

    def __init__(self, name: str, slots):
        self.name = name
        self.slots = tuple(Slot(*s) for s in slots)
        offsets, k = [], 0
        for slot in self.slots:
            offsets.append(k)
            k += slot.size
        self.offsets = tuple(offsets)
        self.size = k

    def names(self) -> tuple:
        """One name per float (``name``, or ``name_0``, ``name_1``, ... for a slot of several)."""
        out = []
        for slot in self.slots:
            out += [slot.name] if slot.size == 1 else [f"{slot.name}_{i}" for i in range(slot.size)]
        return tuple(out)

    def table(self) -> str:
        """The layout as a reStructuredText table (offset, size, name, unit, meaning)."""
        rows = [(f"{o}" if s.size == 1 else f"{o}:{o + s.size}", s.name, s.unit, s.meaning)
                for o, s in zip(self.offsets, self.slots)]
        widths = [max(len(r[i]) for r in rows + [("slot", "name", "unit", "meaning")]) for i in range(4)]
        rule = "  ".join("=" * w for w in widths)
        line = lambda r: "  ".join(v.ljust(w) for v, w in zip(r, widths)).rstrip()  # noqa: E731
        return "\n".join([rule, line(("slot", "name", "unit", "meaning")), rule, *map(line, rows), rule])
