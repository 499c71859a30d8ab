"""The Python layer itself: records, read, frames without a record, the
memory limit, configs as dicts, bad input as ChainError (never a crash)."""
import math

import polars as pl
import pytest

import chain_toolkit as ct
from conftest import MEMBERS, PRESET, T_END_US, cli


def test_run_record_is_typed(py_run):
    rec = py_run.run
    assert isinstance(rec, ct.RunRecord)
    assert rec.grain_count == 38 and rec.grains[0].count == 38
    assert rec.grains[0].material == "stainless-steel"
    assert rec.dt_us == rec.time_step.dt_us > 0
    assert rec.t_end_us == T_END_US
    assert rec.ensemble.members == MEMBERS and rec.members == list(range(MEMBERS))
    assert rec.initial_energy.total == pytest.approx(rec.initial_energy.kinetic + rec.initial_energy.potential)
    assert rec.summary.samples * 38 * MEMBERS == py_run.df.height
    assert 0 <= rec.summary.max_rel_energy_error < 1e-5
    df, record = py_run
    assert df is py_run.df and record is rec


def test_read_every_kind_of_file(cli_files):
    traj = ct.read(cli_files["traj"])
    assert traj.run.grain_count == 38 and traj.stages == []
    assert set(traj.df.columns) >= {"t_us", "member", "grain", "x_mm", "v_mm_per_us"}
    vmax = ct.read(cli_files["vmax"])
    assert vmax.stages[-1].stage == "vmax" and vmax.stages[-1].tool == "chain-analyze"
    assert vmax.run == traj.run
    fit = ct.read(cli_files["fit"])
    assert isinstance(fit, ct.FitResult) and fit.model == "erfc"
    assert math.isfinite(fit["sigma_us"].value)
    lazy = ct.read(cli_files["traj"], lazy=True)
    assert lazy._df is None and lazy.lazy().select(pl.len()).collect().item() == traj.df.height


def test_read_refuses_what_is_not_ours(tmp_path):
    p = tmp_path / "x.json"
    p.write_text('{"a": 1}')
    with pytest.raises(ct.ChainError, match="neither a fit result"):
        ct.read(p)
    with pytest.raises(ct.ChainError, match="no such file"):
        ct.read(tmp_path / "missing.parquet")


def test_derived_frame_needs_its_record(py_run):
    late = py_run.df.filter(pl.col("t_us") >= 1000.0)
    with pytest.raises(ct.ChainError, match="record="):
        ct.analyze.vmax(late)
    # With its record the frame is checked against it, as a file is: here
    # half the samples are missing.
    with pytest.raises(ct.ChainError, match="samples.*chain.run.summary.samples records"):
        ct.analyze.vmax(late, record=py_run.run)
    # A copy of the whole frame (a new frame) with its record is the run.
    whole = ct.analyze.vmax(py_run.df.clone(), record=py_run.run)
    assert whole.df.equals(ct.analyze.vmax(py_run).df)


def test_memory_limit_refuses_before_running(tmp_path):
    with pytest.raises(ct.ChainError, match="output=PATH"):
        ct.run(PRESET, t_end_us=T_END_US, members=MEMBERS, max_memory_bytes=1000)


def test_config_as_dict():
    config = {
        "grains": [{"count": 8, "radius_mm": 6.0, "material": "stainless-steel"}],
        "walls": {"left": {"material": "rubber-hard"}, "right": {"d_w": 19.0}},
        "kicks": [{"grain": 1, "v_mm_per_us": 9.899e-5}],
        "dt_us": "auto",
        "t_end_us": 200.0,
        "sample_every_us": 1.0,
    }
    t = ct.run(config)
    assert t.run.grain_count == 8 and t.df.height == 201 * 8
    assert t.run.config == config


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: ct.run(PRESET, t_end_us=-1), "chain-sim: error: "),
        (lambda: ct.run(PRESET, kernel="fast"), "kernel"),
        (lambda: ct.run(PRESET, members=0), "chain-sim: error: "),
        (lambda: ct.run("/no/such/config.json"), "chain-sim: error: /no/such/config.json"),
        (lambda: ct.analyze.vmax("/no/such.parquet"), "chain-analyze: error: "),
        (lambda: ct.analyze.fluctuation("/no/such.parquet", bogus=1), "unexpected argument"),
        (lambda: ct.analyze.vmax(42), "expected a path"),
        (lambda: ct.fit.erfc("/no/such.parquet"), "chain-fit: error: "),
    ],
)
def test_bad_input_is_one_clear_error(call, message):
    with pytest.raises(ct.ChainError) as e:
        call()
    assert message in str(e.value)
    assert "\n" not in str(e.value)


def test_fit_of_a_trajectory_is_an_error_not_a_crash(cli_files):
    # The wrong table for the model: chain-fit's own message.
    with pytest.raises(ct.ChainError, match="chain-fit: error: "):
        ct.fit.erfc(cli_files["traj"])


def test_many_analyses_in_one_read(py_run):
    tables = ct.analyze.many(py_run, vmax=True, fluctuation=True, fluctuation_tau_us=100.0)
    assert set(tables) == {"vmax", "fluctuation"}
    assert tables["vmax"].df.equals(ct.analyze.vmax(py_run).df)
    assert tables["fluctuation"].df.equals(ct.analyze.fluctuation(py_run, tau_us=100.0).df)


def test_many_runs_waves_and_lyapunov(py_run):
    tables = ct.analyze.many(py_run, waves=True, lyapunov=True, waves_margin=5, lyapunov_from_us=500.0)
    assert set(tables) == {"waves", "lyapunov"}
    assert tables["waves"].df.equals(ct.analyze.waves(py_run, margin=5).df)
    lyapunov = ct.analyze.lyapunov(py_run, from_us=500.0)
    assert tables["lyapunov"].df.equals(lyapunov.df)
    assert tables["lyapunov"].result == lyapunov.result


def test_output_keeps_the_table(py_run, tmp_path):
    out = tmp_path / "vmax.parquet"
    t = ct.analyze.vmax(py_run, output=out)
    assert out.is_file() and t.path == str(out)
    assert ct.read(out).df.equals(t.df)


def test_read_verifies_the_checksum(cli_files, tmp_path):
    # The CLI's vmax table with one value changed and its metadata (the
    # checksum included) kept: the reader refuses it, as the CLI's would.
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pq.read_table(cli_files["vmax"])
    v = table.column("vmax_mm_per_us").to_pylist()
    v[3] *= 2
    changed = table.set_column(table.schema.get_field_index("vmax_mm_per_us"),
                               "vmax_mm_per_us", pa.array(v))
    bad = tmp_path / "changed.parquet"
    pq.write_table(changed.replace_schema_metadata(table.schema.metadata), bad)
    done = cli("chain-fit", "erfc", bad, "-o", tmp_path / "fit.json", check=False)
    assert done.returncode == 1
    with pytest.raises(ct.ChainError, match="chain-toolkit: error: .*chain.checksum"):
        ct.read(bad)
    with pytest.raises(ct.ChainError) as e:
        ct.fit.erfc(bad)
    assert str(e.value) == done.stderr.strip()


def test_ctrl_c_stays_keyboard_interrupt(tmp_path):
    # In a fresh interpreter: a run (which would start chain-io's signal
    # watcher), then SIGINT to itself: KeyboardInterrupt, not the end.
    import subprocess
    import sys

    code = (
        "import os, signal, time\n"
        "import chain_toolkit as ct\n"
        "ct.run('preset:steel-n38-dw-19', t_end_us=100)\n"
        "try:\n"
        "    os.kill(os.getpid(), signal.SIGINT); time.sleep(2); print('ignored')\n"
        "except KeyboardInterrupt:\n"
        "    print('KeyboardInterrupt')\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert (done.returncode, done.stdout.strip()) == (0, "KeyboardInterrupt"), done.stderr


def test_a_panic_is_a_chain_error():
    from chain_toolkit import _native

    with pytest.raises(ct.ChainError, match="internal error .*a panic on purpose"):
        _native._panic_for_tests()
    # The interpreter goes on, and so does the library.
    assert ct.run(PRESET, t_end_us=100).run.grain_count == 38


def test_output_that_is_the_input_is_refused_as_by_the_cli(cli_files, tmp_path):
    traj = tmp_path / "traj.parquet"
    traj.write_bytes(cli_files["traj"].read_bytes())
    done = cli("chain-analyze", "vmax", traj, "-o", traj, check=False)
    assert done.returncode == 1
    with pytest.raises(ct.ChainError) as e:
        ct.analyze.vmax(traj, output=traj)
    assert str(e.value) == done.stderr.strip()
    assert traj.read_bytes() == cli_files["traj"].read_bytes()


def test_negative_values_reach_the_option(cli_files):
    done = cli("chain-analyze", "contacts", cli_files["traj"], "-o", "/dev/null", "--from-us", "-5", check=False)
    with pytest.raises(ct.ChainError) as e:
        ct.analyze.contacts(cli_files["traj"], from_us=-5.0)
    assert done.returncode == 1 and "-5.0" in done.stderr
    assert str(e.value) == done.stderr.strip()


def test_the_readme_example_runs(capsys):
    # The README's Python section, its code block run as it stands.
    from conftest import REPO

    text = (REPO / "README.md").read_text()
    section = text.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    exec(compile(code, "README.md (Python)", "exec"), {})
    dt, members, sigma = capsys.readouterr().out.split()
    assert int(members) == 8 and float(dt) > 0 and math.isfinite(float(sigma))
