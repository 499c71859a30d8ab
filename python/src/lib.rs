//! `chain_toolkit._native`: the toolkit's libraries inside the Python
//! process, under the pure-Python layer in `chain_toolkit/`.
//!
//! * [`run`] is `chain-sim run` through `chain_sim::run`: the same config
//!   loading, overrides, engine choice and trajectory writer, so its file is
//!   the one the CLI writes for the same inputs.
//! * [`analyze`] and [`fit`] take a command line (without the tool's name)
//!   and run it through the binaries' own subcommand modules:
//!   `chain_analyze::cmd`, and `crates/chain-fit/src/cmd/` compiled in here
//!   (that binary keeps its options there, not in its library): every
//!   option means exactly what it means on the command line, with the same
//!   checks and the same messages, and the same library code computes the
//!   table or the fit. Nothing is shelled out.
//! * [`read_arrow`] reads a table through chain-io's reader (the checksum
//!   verified as the CLI's stages verify it) and hands its record batches
//!   to Python through the Arrow C stream interface: polars takes the
//!   buffers without a copy.
//!
//! Every error is a `ChainError` whose message is the line the CLI prints
//! (`TOOL: error: …`); a panic becomes one too, never a crash of Python.

use std::ffi::CStr;
use std::panic::{AssertUnwindSafe, catch_unwind};

use arrow_array::ffi_stream::FFI_ArrowArrayStream;
use arrow_array::{RecordBatch, RecordBatchIterator};

use clap::{Parser, Subcommand};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyCapsule;

// The binaries' subcommand modules: chain-analyze's from its library;
// chain-fit's compiled in here (its binary uses all of them; here some
// helpers go unused).
use chain_analyze::cmd as analyze_cmd;
#[allow(dead_code, unused_imports, unused_macros)]
#[path = "../../crates/chain-fit/src/cmd/mod.rs"]
mod fit_cmd;

create_exception!(
    _native,
    ChainError,
    PyException,
    "An error of the chain toolkit: the one line the command-line tool prints."
);

/// The one line the CLI prints for an error of `tool`.
fn error_line(tool: &str, err: &dyn std::fmt::Display) -> PyErr {
    ChainError::new_err(chain_io::cli::line(
        &format!("{tool}: error: "),
        &err.to_string(),
        "",
    ))
}

/// Runs `work` without the GIL, a panic turned into a `ChainError`.
fn guarded<T: Send>(
    py: Python<'_>,
    tool: &str,
    work: impl FnOnce() -> PyResult<T> + Send,
) -> PyResult<T> {
    py.detach(|| match catch_unwind(AssertUnwindSafe(work)) {
        Ok(result) => result,
        Err(payload) => {
            let what = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                .unwrap_or_else(|| "unknown".into());
            Err(ChainError::new_err(format!(
                "{tool}: error: internal error (a bug; please report it): {what}"
            )))
        }
    })
}

/// A clap mistake as the CLI's one line (`TOOL: error: … (see TOOL --help)`).
fn usage_error(tool: &str, e: &clap::Error) -> PyErr {
    let rendered = e.render().to_string();
    let first = rendered
        .lines()
        .next()
        .unwrap_or_default()
        .trim_start_matches("error: ");
    ChainError::new_err(chain_io::cli::line(
        &format!("{tool}: error: "),
        first,
        &format!(" (see {tool} --help)"),
    ))
}

/// What `run` returns: the record as the file's `chain.run` JSON, the
/// warnings the CLI prints and its summary line.
type RunResult = (String, Vec<String>, String);

/// `chain-sim run CONFIG -o OUTPUT [overrides]`; returns the run record
/// (JSON), the warnings and the summary line.
#[pyfunction]
#[pyo3(signature = (config, output, *, t_end_us=None, sample_every_us=None, dt_us=None,
                    members=None, seed=None, perturbation=None, steel_clock=false,
                    kernel="fastest", strict=false, energy_tolerance=None,
                    only_members=None, threads=None, allow_large=false))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    config: String,
    output: String,
    t_end_us: Option<f64>,
    sample_every_us: Option<f64>,
    dt_us: Option<String>,
    members: Option<i64>,
    seed: Option<u64>,
    perturbation: Option<f64>,
    steel_clock: bool,
    kernel: &str,
    strict: bool,
    energy_tolerance: Option<f64>,
    only_members: Option<(u32, u32)>,
    threads: Option<u16>,
    allow_large: bool,
) -> PyResult<RunResult> {
    const TOOL: &str = "chain-sim";
    let kernel =
        <chain_sim::engine::kernel::KernelRequest as clap::ValueEnum>::from_str(kernel, false)
            .map_err(|_| {
                ChainError::new_err(format!(
                    "{TOOL}: error: kernel: expected fastest, exact, avx2 or avx512, got `{}`",
                    chain_io::clip(kernel)
                ))
            })?;
    guarded(py, TOOL, move || {
        let err = |e: chain_sim::SimError| error_line(TOOL, &e);
        if let Some(tol) = energy_tolerance
            && !(tol > 0.0 && tol.is_finite())
        {
            return Err(ChainError::new_err(format!(
                "{TOOL}: error: energy_tolerance: expected a number > 0, got {tol:?}"
            )));
        }
        if threads == Some(0) {
            return Err(ChainError::new_err(format!(
                "{TOOL}: error: threads: expected at least 1"
            )));
        }
        let config_file = Some(&config).filter(|c| !c.starts_with("preset:"));
        chain_io::guard::check(config_file, [&output]).map_err(|e| error_line(TOOL, &e))?;
        let loaded = ConfigArgs {
            t_end_us,
            sample_every_us,
            dt_us,
            members,
            seed,
            perturbation,
            steel_clock,
        }
        .load(&config)
        .map_err(err)?;
        let options = chain_sim::RunOptions {
            strict,
            energy_tolerance: energy_tolerance.unwrap_or(chain_sim::DEFAULT_ENERGY_TOLERANCE),
            progress: false,
            kernel,
            only_members,
            allow_large,
            print_plan: false,
            checkpoint: None,
            threads: threads.map_or(0, usize::from),
            energies_only: false,
        };
        let target = chain_io::OutputTarget::parse(&output);
        let outcome = chain_sim::run(
            &loaded.config,
            loaded.as_given,
            &loaded.source,
            &target,
            &options,
        )
        .map_err(err)?;
        let record = serde_json::to_string(&outcome.record)
            .map_err(|e| ChainError::new_err(format!("{TOOL}: error: the run record: {e}")))?;
        let summary = outcome.summary_line(&output);
        Ok((record, outcome.warnings, summary))
    })
}

/// The keywords `run` and `plan` share: chain-sim's flags over the config
/// (`--t-end-us`, …, `--steel-clock`), one struct so that both load a
/// config alike.
struct ConfigArgs {
    t_end_us: Option<f64>,
    sample_every_us: Option<f64>,
    dt_us: Option<String>,
    members: Option<i64>,
    seed: Option<u64>,
    perturbation: Option<f64>,
    steel_clock: bool,
}

impl ConfigArgs {
    /// `config` (a path or `preset:NAME`) loaded with these overrides, as
    /// `chain-sim run CONFIG [flags]` loads it.
    fn load(self, config: &str) -> Result<chain_sim::LoadedConfig, chain_sim::SimError> {
        let overrides = chain_sim::Overrides {
            t_end_us: self.t_end_us,
            sample_every_us: self.sample_every_us,
            dt_us: self.dt_us,
            members: self.members,
            seed: self.seed,
            perturbation: self.perturbation,
            // `--set POINTER=VALUE`: a dict config carries its fields.
            set: Vec::new(),
        };
        let overrides = on_steel_clock(config, overrides, self.steel_clock)?;
        chain_sim::load_config(config, &overrides)
    }
}

/// `--steel-clock`: the run length and sample interval, given on the
/// steel clock, on the config's own (`chain_sim::steel_clock`, as
/// `chain-sim run` does); the overrides unchanged without it.
fn on_steel_clock(
    config: &str,
    mut overrides: chain_sim::Overrides,
    steel_clock: bool,
) -> Result<chain_sim::Overrides, chain_sim::SimError> {
    if !steel_clock {
        return Ok(overrides);
    }
    let (Some(t), Some(every)) = (overrides.t_end_us, overrides.sample_every_us) else {
        return Err(chain_sim::SimError::Usage(
            "steel_clock=True needs t_end_us and sample_every_us (on the steel clock)".into(),
        ));
    };
    let (t, every) = chain_sim::on_steel_clock(config, &overrides, t, every)?;
    (overrides.t_end_us, overrides.sample_every_us) = (Some(t), Some(every));
    Ok(overrides)
}

/// The rows and uncompressed bytes of the trajectory `config` (with the
/// overrides) would write, from the plan alone: nothing is integrated.
#[pyfunction]
#[pyo3(signature = (config, *, t_end_us=None, sample_every_us=None, dt_us=None,
                    members=None, seed=None, perturbation=None, steel_clock=false,
                    only_members=None))]
#[allow(clippy::too_many_arguments)]
fn plan(
    py: Python<'_>,
    config: String,
    t_end_us: Option<f64>,
    sample_every_us: Option<f64>,
    dt_us: Option<String>,
    members: Option<i64>,
    seed: Option<u64>,
    perturbation: Option<f64>,
    steel_clock: bool,
    only_members: Option<(u32, u32)>,
) -> PyResult<(u64, u64)> {
    const TOOL: &str = "chain-sim";
    guarded(py, TOOL, move || {
        let err = |e: chain_sim::SimError| error_line(TOOL, &e);
        let loaded = ConfigArgs {
            t_end_us,
            sample_every_us,
            dt_us,
            members,
            seed,
            perturbation,
            steel_clock,
        }
        .load(&config)
        .map_err(err)?;
        chain_sim::cost::refuse_past_memory(
            &loaded.config,
            only_members,
            false,
            true,
            &loaded.source,
        )
        .map_err(err)?;
        let sim = chain_sim::Simulation::with_options(
            &loaded.config,
            &loaded.source,
            chain_sim::SimulationOptions {
                kernel: chain_sim::engine::kernel::KernelRequest::Fastest,
                only_members,
                threads: 1,
            },
        )
        .map_err(err)?;
        let cost = sim.cost();
        Ok((cost.rows, cost.uncompressed_bytes()))
    })
}

/// chain-analyze's subcommands, as its `main.rs` lists them.
#[derive(Parser)]
#[command(name = "chain-analyze")]
struct AnalyzeCli {
    #[command(subcommand)]
    command: AnalyzeCommand,
}

#[derive(Subcommand)]
enum AnalyzeCommand {
    Energy(analyze_cmd::energy::Args),
    KeDensity(analyze_cmd::ke_density::Args),
    Vmax(analyze_cmd::vmax::Args),
    Fluctuation(analyze_cmd::fluctuation::Args),
    Velocities(analyze_cmd::velocities::Args),
    Contacts(analyze_cmd::contacts::Args),
    Forces(analyze_cmd::forces::Args),
    Impulse(analyze_cmd::impulse::Args),
    Spectrum(analyze_cmd::spectrum::Args),
    Summary(analyze_cmd::summary::Args),
    Ensemble(analyze_cmd::ensemble::Args),
    Walls(analyze_cmd::walls::Args),
    Ergodicity(analyze_cmd::ergodicity::Args),
    Waves(analyze_cmd::waves::Args),
    Lyapunov(analyze_cmd::lyapunov::Args),
    Transmission(analyze_cmd::transmission::Args),
    Many(analyze_cmd::many::Args),
}

/// `chain-analyze ARGS…` (ARGS without the tool's name), in process.
#[pyfunction]
fn analyze(py: Python<'_>, args: Vec<String>) -> PyResult<()> {
    const TOOL: &str = "chain-analyze";
    // Parsed without the GIL too: the parsed `many` holds analyses that
    // are not Send.
    guarded(py, TOOL, move || {
        let cli = AnalyzeCli::try_parse_from(std::iter::once(TOOL.to_owned()).chain(args))
            .map_err(|e| usage_error(TOOL, &e))?;
        use analyze_cmd::run as single;
        let result = match cli.command {
            AnalyzeCommand::Energy(a) => single(a),
            AnalyzeCommand::KeDensity(a) => single(a),
            AnalyzeCommand::Vmax(a) => single(a),
            AnalyzeCommand::Fluctuation(a) => single(a),
            AnalyzeCommand::Velocities(a) => single(a),
            AnalyzeCommand::Contacts(a) => single(a),
            AnalyzeCommand::Forces(a) => single(a),
            AnalyzeCommand::Impulse(a) => single(a),
            AnalyzeCommand::Spectrum(a) => single(a),
            AnalyzeCommand::Summary(a) => analyze_cmd::summary::run(a),
            AnalyzeCommand::Ensemble(a) => analyze_cmd::ensemble::run(a),
            AnalyzeCommand::Walls(a) => single(a),
            AnalyzeCommand::Ergodicity(a) => single(a),
            AnalyzeCommand::Waves(a) => single(a),
            AnalyzeCommand::Lyapunov(a) => single(a),
            AnalyzeCommand::Transmission(a) => single(a),
            AnalyzeCommand::Many(a) => analyze_cmd::many::run(a),
        };
        result.map_err(|e| error_line(TOOL, &e))
    })
}

/// chain-fit's subcommands, as its `main.rs` lists them.
#[derive(Parser)]
#[command(name = "chain-fit")]
struct FitCli {
    #[command(subcommand)]
    command: FitCommand,
}

#[derive(Subcommand)]
enum FitCommand {
    Erfc(fit_cmd::erfc::Args),
    Powerlaw(fit_cmd::powerlaw::Args),
    Line(fit_cmd::line::Args),
    Quadratic(fit_cmd::quadratic::Args),
    Maxwell(fit_cmd::maxwell::Args),
    KappaTail(fit_cmd::kappa_tail::Args),
    Collect(fit_cmd::collect::Args),
}

/// `chain-fit ARGS…` in process; returns whether every fit converged (the
/// CLI's exit status 0 or 3) and the notices it prints as warnings.
#[pyfunction]
fn fit(py: Python<'_>, args: Vec<String>) -> PyResult<(bool, Vec<String>)> {
    const TOOL: &str = "chain-fit";
    guarded(py, TOOL, move || {
        let cli = FitCli::try_parse_from(std::iter::once(TOOL.to_owned()).chain(args))
            .map_err(|e| usage_error(TOOL, &e))?;
        let done = match cli.command {
            FitCommand::Erfc(a) => fit_cmd::erfc::run(a),
            FitCommand::Powerlaw(a) => fit_cmd::powerlaw::run(a),
            FitCommand::Line(a) => fit_cmd::line::run(a),
            FitCommand::Quadratic(a) => fit_cmd::quadratic::run(a),
            FitCommand::Maxwell(a) => fit_cmd::maxwell::run(a),
            FitCommand::KappaTail(a) => fit_cmd::kappa_tail::run(a),
            FitCommand::Collect(a) => {
                return fit_cmd::collect::run(a)
                    .map(|_| (true, Vec::new()))
                    .map_err(|e| error_line(TOOL, &e));
            }
        }
        .map_err(|e| error_line(TOOL, &e))?;
        let notices = done.notices.iter().map(|n| n.to_string()).collect();
        Ok((done.converged, notices))
    })
}

/// A table's record batches, given once to an Arrow consumer through the
/// Arrow PyCapsule interface (`__arrow_c_stream__`: polars, pyarrow).
#[pyclass(module = "chain_toolkit._native")]
struct ArrowStream {
    schema: arrow_schema::SchemaRef,
    batches: Option<Vec<RecordBatch>>,
}

#[pymethods]
impl ArrowStream {
    /// The batches as a C stream in a capsule; the buffers move to the
    /// consumer (a second call is an error: they are gone).
    #[pyo3(signature = (requested_schema=None))]
    fn __arrow_c_stream__<'py>(
        &mut self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyCapsule>> {
        // The schema is the file's; a consumer asking for another casts.
        let _ = requested_schema;
        let batches = self.batches.take().ok_or_else(|| {
            ChainError::new_err("chain-toolkit: error: this Arrow stream was consumed already")
        })?;
        let reader = RecordBatchIterator::new(batches.into_iter().map(Ok), self.schema.clone());
        let stream = FFI_ArrowArrayStream::new(Box::new(reader));
        const NAME: &CStr = c"arrow_array_stream";
        PyCapsule::new_with_value(py, stream, NAME)
    }
}

/// Reads the Parquet table at `path` through chain-io's reader, every
/// column, the checksum (`chain.checksum`) verified when the file has one.
#[pyfunction]
fn read_arrow(py: Python<'_>, path: String) -> PyResult<ArrowStream> {
    const TOOL: &str = "chain-toolkit";
    guarded(py, TOOL, move || {
        let err = |e: chain_io::Error| error_line(TOOL, &e);
        let reader = chain_io::TableReader::open(&path).map_err(err)?;
        let file_schema = reader.schema().clone();
        let names: Vec<String> = reader
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        let columns: Vec<&str> = names.iter().map(String::as_str).collect();
        let batches = reader
            .batches(&columns, 1 << 20)
            .map_err(err)?
            .collect::<Result<Vec<_>, _>>()
            .map_err(err)?;
        // The batches' schema; the file's for a table without rows.
        let schema = batches.first().map_or(file_schema, RecordBatch::schema);
        Ok(ArrowStream {
            schema,
            batches: Some(batches),
        })
    })
}

/// Starts chain-io's signal watcher now (an output opened in `folder` and
/// dropped), so that the Python layer can put back the handlers Python
/// had (SIGINT's KeyboardInterrupt) once, at import: the watcher, started
/// by a stage's first output, would otherwise end the process on Ctrl-C
/// after removing its temporaries, as the CLI does.
#[pyfunction]
fn start_signal_watcher(py: Python<'_>, folder: String) -> PyResult<()> {
    const TOOL: &str = "chain-toolkit";
    guarded(py, TOOL, move || {
        let target = chain_io::OutputTarget::File(std::path::Path::new(&folder).join("signals"));
        drop(target.open().map_err(|e| error_line(TOOL, &e))?);
        Ok(())
    })
}

/// Panics inside [`guarded`], as a bug in a stage would: the test that a
/// panic reaches Python as a `ChainError`, not as a crash.
#[pyfunction]
fn _panic_for_tests(py: Python<'_>) -> PyResult<()> {
    guarded(py, "chain-toolkit", || -> PyResult<()> {
        panic!("a panic on purpose")
    })
}

/// The version of the toolkit's crates compiled in.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ChainError", m.py().get_type::<ChainError>())?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add_function(wrap_pyfunction!(read_arrow, m)?)?;
    m.add_function(wrap_pyfunction!(start_signal_watcher, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_class::<ArrowStream>()?;
    Ok(())
}
