"""The Python blocks of the README and docs/guide.md run as they stand.

Each document's shell commands run first, in order, in a fresh folder
(crates/chain-testkit/tests/doc_commands.rs checks them on their own; here
they make the files the Python blocks read), then every ```python block in
that folder. The guide's first ```json block, the run description it
explains, is the folder's my-chain.json, as in doc_commands.rs."""
import os
import re
import subprocess

import pytest

from conftest import BIN, REPO

TOOLS = ("chain-sim", "chain-analyze", "chain-fit", "chain-report")


def blocks(text, lang):
    return re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)


def command_lines(block):
    out, pending = [], ""
    for line in block.splitlines():
        t = line.strip()
        if not pending and (not t or t.startswith("#")):
            continue
        if t.endswith("\\"):
            pending += t[:-1].strip() + " "
            continue
        out.append(pending + t)
        pending = ""
    return out


@pytest.mark.parametrize("doc", ["README.md", "docs/guide.md"])
def test_the_python_blocks_run(doc, tmp_path, monkeypatch, capsys):
    text = (REPO / doc).read_text()
    (tmp_path / "pipelines").symlink_to(REPO / "pipelines")
    if doc != "README.md":
        (tmp_path / "my-chain.json").write_text(blocks(text, "json")[0])
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}")
    for line in (l for b in blocks(text, "sh") for l in command_lines(b)):
        if line.split()[0] in TOOLS:
            subprocess.run(["bash", "-eu", "-o", "pipefail", "-c", line], cwd=tmp_path, env=env, check=True,
                           capture_output=True)
    code = blocks(text, "python")
    assert code, f"{doc}: no Python block"
    monkeypatch.chdir(tmp_path)
    for i, block in enumerate(code):
        exec(compile(block, f"{doc} (Python block {i + 1})", "exec"), {})
    assert capsys.readouterr().out.strip()
