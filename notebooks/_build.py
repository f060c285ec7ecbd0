"""Write the teaching notebooks from the cell sources below (outputs stripped).

Run ``python notebooks/_build.py`` after editing a notebook's cells here; the test
suite executes the written ``.ipynb`` files (tests/test_notebooks.py).
"""

from __future__ import annotations

import os
import sys

import nbformat as nbf

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from _cells import NOTEBOOKS  # noqa: E402


def build() -> list[str]:
    out = []
    for name, cells in NOTEBOOKS.items():
        nb = nbf.v4.new_notebook()
        nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
        for kind, src in cells:
            src = src.strip("\n")
            nb.cells.append(nbf.v4.new_markdown_cell(src) if kind == "md" else nbf.v4.new_code_cell(src))
        path = os.path.join(HERE, f"{name}.ipynb")
        nbf.write(nb, path)
        out.append(path)
    return out


if __name__ == "__main__":
    for p in build():
        print(p)
