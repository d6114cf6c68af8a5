"""Export the ascent Diagram for design reviews (the builders are in nasp_drake.simulation.builders).

    python -m nasp_drake.diagram --out diagrams/

Writes ``nasp_ascent.dot`` (Drake's GetGraphvizString) and, where Graphviz's ``dot`` is
installed (Debian package graphviz), ``nasp_ascent.svg``; the same for the open-loop plant
Diagram. The graph shows systems and named ports only: it does not depend on the table values.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np


def stable_graphviz(text: str) -> str:
    """Drake's Graphviz text with the same bytes on every run: system ids numbered in order of first appearance
    (Drake's count the systems the process made before) and the edges sorted (Drake lists them in hash order)."""
    import re

    ids = {}

    def renumber(match):
        return match.group(1) + str(ids.setdefault(match.group(2), len(ids)))

    text = re.sub(r"(\bs|cluster|digraph _)(\d+)", renumber, text)
    lines = text.split("\n")
    edges = [k for k, line in enumerate(lines) if " -> " in line]
    for k, line in zip(edges, sorted(lines[k] for k in edges)):
        lines[k] = line
    return "\n".join(lines)


def export(out_dir: Path, table_dir=None, max_depth=1) -> list[Path]:
    """Write the .dot (and .svg where possible) files; returns the paths written.

    ``table_dir``: the vehicle tables (default: nasp_drake.model.vehicle.tables.default_table_dir()).
    """
    from .gnc.decision import nominal_decision
    from .runtime.records import prepare_out_dir
    from .simulation.builders import build_ascent_diagram, build_open_loop_diagram
    from .simulation.runner import load_tables
    from .model.vehicle import model as M

    prepare_out_dir(out_dir)
    vehicle = load_tables(table_dir)
    params = vehicle.params(0.0)
    diagrams = {
        "nasp_ascent": build_ascent_diagram(vehicle, params, nominal_decision().gnc()).diagram,
        "nasp_open_loop": build_open_loop_diagram(vehicle, params, np.zeros(M.U_SIZE)).diagram,
    }
    written = []
    dot = shutil.which("dot")
    for name, diagram in diagrams.items():
        path = out_dir / f"{name}.dot"
        path.write_text(stable_graphviz(diagram.GetGraphvizString(max_depth=max_depth)))
        written.append(path)
        if dot:
            svg = out_dir / f"{name}.svg"
            subprocess.run([dot, "-Tsvg", str(path), "-o", str(svg)], check=True)
            written.append(svg)
    return written


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m nasp_drake.diagram", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("diagrams"), help="output directory (default diagrams/)")
    parser.add_argument("--tables", type=Path, default=None,
                        help="folder of the vehicle tables (default: $NASP_DRAKE_TABLES, else the repository's "
                             "tables/, else the copy installed with the package)")
    args = parser.parse_args(argv)
    try:
        written = export(args.out, args.tables)
    except (ValueError, KeyError) as exc:  # TableError is a ValueError
        parser.exit(2, f"error: {exc}\n")
    except subprocess.CalledProcessError as exc:
        parser.exit(1, f"error: Graphviz dot failed ({exc})\n")
    for path in written:
        print(path)
    if not any(p.suffix == ".svg" for p in written):
        print("note: Graphviz 'dot' not found; only .dot files written (apt-get install graphviz for SVG)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
