"""The CLI the package is compared with: the repository's release binaries
(``make build``; CHAIN_TOOLKIT_BIN names another folder)."""
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("CHAIN_TOOLKIT_BIN", REPO / "target" / "release"))

# A short ensemble: 4 members of the paper's N = 38 steel chain, 2 ms.
PRESET = "preset:steel-n38-dw-19"
T_END_US = 2000.0
MEMBERS = 4


def cli(tool, *args, check=True):
    """Runs one of the binaries; returns the completed process."""
    exe = BIN / tool
    if not exe.is_file():
        pytest.fail(f"{exe} not built: run `make build` (or set CHAIN_TOOLKIT_BIN)")
    done = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
    if check and done.returncode != 0:
        pytest.fail(f"{tool} {' '.join(map(str, args))}: exit {done.returncode}: {done.stderr}")
    return done


@pytest.fixture(scope="session")
def cli_files(tmp_path_factory):
    """The CLI's trajectory, vmax table and erfc fit of the short ensemble."""
    d = tmp_path_factory.mktemp("cli")
    traj, vmax, fit = d / "traj.parquet", d / "vmax.parquet", d / "fit.json"
    cli("chain-sim", "run", PRESET, "--t-end-us", T_END_US, "--members", MEMBERS, "-q", "-o", traj)
    cli("chain-analyze", "vmax", traj, "-o", vmax)
    cli("chain-fit", "erfc", vmax, "-o", fit)
    return {"dir": d, "traj": traj, "vmax": vmax, "fit": fit}


@pytest.fixture(scope="session")
def py_run():
    """The same run through ct.run, in memory."""
    import chain_toolkit as ct

    return ct.run(PRESET, t_end_us=T_END_US, members=MEMBERS)
