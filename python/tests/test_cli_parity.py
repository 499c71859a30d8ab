"""Exactly the CLI's numbers for the same inputs: the trajectory, analyses
(on a file and on an in-memory frame) and the erfc fit, compared value for
value (no tolerance)."""
import json
import re

import polars as pl
import pytest

import chain_toolkit as ct
from conftest import MEMBERS, PRESET, T_END_US, cli


def same_frame(a: pl.DataFrame, b: pl.DataFrame):
    assert a.schema == b.schema
    assert a.height == b.height
    # equals() is exact for floats (no tolerance); NaN would be unequal.
    assert a.equals(b), "frames differ"


def test_run_in_memory_is_the_cli_trajectory(cli_files, py_run):
    want = pl.read_parquet(cli_files["traj"])
    same_frame(py_run.df, want)
    meta = pl.read_parquet_metadata(cli_files["traj"])
    assert py_run.run.raw == json.loads(meta["chain.run"])
    # The record the native run returned is the file's.
    assert json.loads(py_run._returned_record) == py_run.run.raw


def test_run_to_a_file_writes_the_cli_file_byte_for_byte(cli_files, tmp_path):
    out = tmp_path / "traj.parquet"
    t = ct.run(PRESET, t_end_us=T_END_US, members=MEMBERS, output=out)
    assert out.read_bytes() == cli_files["traj"].read_bytes()
    assert t.path == str(out)
    # Streamed: nothing read until asked.
    assert t._df is None
    assert t.lazy().select(pl.len()).collect().item() == t.run.summary.samples * 38 * MEMBERS


def test_exact_kernel_matches_cli_exact(tmp_path):
    cli_out = tmp_path / "cli.parquet"
    cli("chain-sim", "run", "preset:toy-n39-3-rubber", "--t-end-us", 500, "--exact", "-q", "-o", cli_out)
    t = ct.run("preset:toy-n39-3-rubber", t_end_us=500, exact=True)
    same_frame(t.df, pl.read_parquet(cli_out))
    assert t.run.kernel.startswith("exact")


@pytest.mark.parametrize(
    "name, options, flags",
    [
        ("vmax", {}, []),
        ("energy", {}, []),
        ("fluctuation", {"tau_us": 100.0}, ["--tau-us", "100"]),
        ("velocities", {"bins": 21, "last_fraction": 0.5}, ["--bins", "21", "--last-fraction", "0.5"]),
        ("forces", {"contacts": [0, 19, 38]}, ["--contacts", "0,19,38"]),
        ("waves", {}, []),
        ("waves", {"threshold": 0.75, "window_us": 40.0, "margin": 5},
         ["--threshold", "0.75", "--window-us", "40", "--margin", "5"]),
        ("lyapunov", {}, []),
        # Every member's fit ended by the distance (saturated_members 3).
        ("lyapunov", {"from_us": 50.0, "max_distance": 2e-4}, ["--from-us", "50", "--max-distance", "2e-4"]),
    ],
)
def test_analysis_matches_cli(cli_files, py_run, tmp_path, name, options, flags):
    cli_out = tmp_path / f"{name}.parquet"
    cli("chain-analyze", name, cli_files["traj"], "-o", cli_out, *flags)
    want = pl.read_parquet(cli_out)
    want_meta = pl.read_parquet_metadata(cli_out)
    fn = getattr(ct.analyze, name)
    for source in (py_run.df, py_run, str(cli_files["traj"])):
        got = fn(source, **options)
        same_frame(got.df, want)
        if "chain.analyze.result" in want_meta:
            assert got.result == json.loads(want_meta["chain.analyze.result"])
        assert got.run.raw == json.loads(want_meta["chain.run"])
        assert got.stages[-1].stage == json.loads(want_meta["chain.stages"])[-1]["stage"]


@pytest.mark.parametrize("name", ["waves", "lyapunov"])
def test_analysis_to_a_file_writes_the_cli_file_byte_for_byte(cli_files, tmp_path, name):
    cli_out, py_out = tmp_path / f"cli-{name}.parquet", tmp_path / f"py-{name}.parquet"
    cli("chain-analyze", name, cli_files["traj"], "-o", cli_out)
    t = getattr(ct.analyze, name)(cli_files["traj"], output=py_out)
    assert py_out.read_bytes() == cli_out.read_bytes()
    assert t.path == str(py_out)


def test_every_cli_analysis_is_in_ct_analyze():
    # The subcommands `chain-analyze --help` lists, as Python names.
    help_text = cli("chain-analyze", "--help").stdout
    listed = help_text.split("Commands:")[1].split("\n\n")[0]
    # A name starts its line after two spaces; a wrapped description is
    # indented further.
    names = [m.group(1).replace("-", "_") for m in re.finditer(r"^  (\S+)", listed, flags=re.M)]
    names.remove("help")
    assert "waves" in names and "lyapunov" in names
    assert sorted(names) == sorted(n for n in ct.analyze.__all__ if n != "run")
    for n in names:
        assert callable(getattr(ct.analyze, n))


def test_erfc_fit_matches_cli(cli_files, py_run):
    want = json.loads(cli_files["fit"].read_text())
    vmax = ct.analyze.vmax(py_run.df)
    got = ct.fit.erfc(vmax)
    assert got.converged
    for key in ("parameters", "derived", "covariance", "statistics", "range", "uncertainty"):
        assert got.raw[key] == want[key], key
    assert got.raw["solver"]["iterations"] == want["solver"]["iterations"]
    sigma = got["sigma_us"]
    assert sigma.value == want["parameters"]["sigma_us"]["value"] and sigma.unit == "us"
    assert got.run.raw == want["provenance"]["run"]


def test_error_is_the_cli_line():
    done = cli("chain-sim", "run", "preset:no-such", "-o", "/dev/null", check=False)
    assert done.returncode == 1
    with pytest.raises(ct.ChainError) as e:
        ct.run("preset:no-such")
    assert str(e.value) == done.stderr.strip()


def test_analysis_error_is_the_cli_line(cli_files):
    done = cli("chain-analyze", "spectrum", cli_files["traj"], "-o", "/dev/null", "--grain", 99, check=False)
    assert done.returncode == 1
    with pytest.raises(ct.ChainError) as e:
        ct.analyze.spectrum(cli_files["traj"], grain=99)
    assert str(e.value) == done.stderr.strip()


def test_steel_clock_run_is_the_cli_file(tmp_path):
    cli_out, py_out = tmp_path / "cli.parquet", tmp_path / "py.parquet"
    args = ["--steel-clock", "--t-end-us", 2000, "--sample-every-us", 10]
    cli("chain-sim", "run", "preset:homogeneous-n38-teflon", *args, "-q", "-o", cli_out)
    t = ct.run("preset:homogeneous-n38-teflon", steel_clock=True, t_end_us=2000,
               sample_every_us=10, output=py_out)
    assert py_out.read_bytes() == cli_out.read_bytes()
    assert t.run.summary.samples == 201 and t.run.raw["clock"]["factor"] != 1.0
    with pytest.raises(ct.ChainError, match="steel_clock=True needs t_end_us and sample_every_us"):
        ct.run("preset:homogeneous-n38-teflon", steel_clock=True, t_end_us=2000)


def test_summary_matches_cli(cli_files, tmp_path):
    out = tmp_path / "summary.json"
    cli("chain-analyze", "summary", cli_files["traj"], "-o", out, "--tau-us", 50, "--last-fraction", 0.5)
    got = ct.analyze.summary(cli_files["traj"], tau_us=50.0, last_fraction=0.5)
    assert got == json.loads(out.read_text())
    read = ct.read(out)
    assert read == got and read.run.grain_count == 38 and read.stages[-1].stage == "summary"


def test_lyapunov_on_one_member_is_the_cli_line(tmp_path):
    one = tmp_path / "one.parquet"
    cli("chain-sim", "run", PRESET, "--t-end-us", 200, "-q", "-o", one)
    out = tmp_path / "lyapunov.parquet"
    done = cli("chain-analyze", "lyapunov", one, "-o", out, check=False)
    assert done.returncode == 1 and "lyapunov needs an ensemble" in done.stderr
    with pytest.raises(ct.ChainError) as e:
        ct.analyze.lyapunov(one, output=out)
    assert str(e.value) == done.stderr.strip()
    assert not out.exists()


def test_lyapunov_fit_error_is_the_cli_line(cli_files):
    # Every member past 1.2e-4 before 500 µs: too few samples to fit.
    flags = ["--from-us", 500, "--max-distance", 1.2e-4]
    done = cli("chain-analyze", "lyapunov", cli_files["traj"], "-o", "/dev/null", *flags, check=False)
    assert done.returncode == 1 and "nothing to fit" in done.stderr
    with pytest.raises(ct.ChainError) as e:
        ct.analyze.lyapunov(cli_files["traj"], from_us=500.0, max_distance=1.2e-4)
    assert str(e.value) == done.stderr.strip()


def test_waves_option_error_is_the_cli_line(cli_files):
    done = cli("chain-analyze", "waves", cli_files["traj"], "-o", "/dev/null", "--threshold", 1.5, check=False)
    assert done.returncode == 1
    with pytest.raises(ct.ChainError) as e:
        ct.analyze.waves(cli_files["traj"], threshold=1.5)
    assert str(e.value) == done.stderr.strip()
