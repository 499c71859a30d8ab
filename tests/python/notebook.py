#!/usr/bin/env python3
"""Executes a notebook of docs/examples with nbclient in a scratch folder
and checks what it printed and drew: every cell ran, the last cell's
output is `sigma_us = S +- E` with S finite and > 0, and the figure it saved
is a PNG. The notebook in the repository is left as it is (no outputs).

    notebook.py docs/examples/python-ensemble.ipynb
"""
import math
import re
import sys
import tempfile
from pathlib import Path

import nbclient
import nbformat

path = Path(sys.argv[1])
nb = nbformat.read(path, as_version=4)
with tempfile.TemporaryDirectory(prefix="notebook-") as work:
    nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": work}}
    ).execute()
    figure = Path(work) / "python-ensemble.png"
    if not figure.is_file() or figure.read_bytes()[:8] != b"\x89PNG\r\n\x1a\n":
        sys.exit(f"{path}: the figure {figure.name} was not drawn")
last = "".join(o.get("text", "") for o in nb.cells[-1].outputs if o.output_type == "stream")
m = re.fullmatch(r"sigma_us = (\S+) \+- (\S+)\n", last)
if not m:
    sys.exit(f"{path}: the last cell printed {last!r}, not `sigma_us = S +- E`")
sigma, err = float(m.group(1)), float(m.group(2))
if not (math.isfinite(sigma) and sigma > 0 and math.isfinite(err)):
    sys.exit(f"{path}: sigma_us = {sigma} +- {err}: not a finite positive fit")
print(f"  {path}: executed, {len(nb.cells)} cells; sigma_us = {sigma:.6g} +- {err:.3g}; figure drawn")
