//! `chain-analyze many IN --ANALYSIS OUT [--ANALYSIS-OPTION VALUE]…`:
//! several analyses over one read of a trajectory.
//!
//! The command line is built from the analyses' own: for every analysis
//! with a table (every [`Single`]), `--NAME OUT` selects it and each option
//! `--OPT` of its subcommand appears as `--NAME-OPT`, with the same values,
//! default and help (copied from the subcommand's clap arguments, so they
//! cannot drift). The options given for an analysis are then handed back
//! to its own subcommand's parser (`NAME --OPT=VALUE … --output=OUT -- IN`),
//! and its own [`Single::analysis`] builds it: an option means exactly what
//! it means alone, and the stage record (parameters included) is the same.
//! Messages name the prefixed options.

use std::ffi::OsString;

use crate::fanout::{self, AnyAnalysis, FanOut};
use crate::{Context, Error, Result};
use chain_io::{OutputTarget, RunRecord};
use clap::error::ErrorKind;
use clap::parser::ValueSource;
use clap::{Arg, ArgAction, ArgMatches, Command};

use super::Single;

const ABOUT: &str = "Several analyses over one read of a trajectory, each to its own table";

const AFTER_HELP: &str = "\
Reads the trajectory once (a file or `-`, a pipe: it is decoded once) and
hands every sample to each analysis named, --NAME OUT writing the table
`chain-analyze NAME IN -o OUT` writes, byte for byte: the same rows, results
and provenance (chain.stages records NAME and its parameters, as alone). An
analysis' options are its subcommand's, prefixed with its name
(`fluctuation --tau-us 50` is `--fluctuation-tau-us 50`), with the same
defaults; `chain-analyze NAME --help` describes them and the columns. Each
analysis runs once per command; `-` (stdout) takes one table at most.

Every output is written to a temporary and appears only once every analysis
has finished; an error (in any of them) leaves none. Outputs that are the
same file, or an output that is the input, are refused before anything is
read. The summary (JSON) and ensemble (a table's reduction) commands are not
analyses of a trajectory's samples and are not offered here.

Examples:
  chain-analyze many traj.parquet --vmax vmax.parquet --energy energy.parquet

  # Five analyses straight from the simulator, the pipe read once:
  chain-sim run my-chain.json -q -o - \\
      | chain-analyze many - --vmax vmax.parquet --energy energy.parquet \\
        --fluctuation kappa.parquet --contacts contacts.parquet \\
        --impulse impulse.parquet

  # The same, in the simulator's process: no trajectory is written, and
  # each table is the one above but for its stage's input (the config):
  chain-sim run my-chain.json -q --analyze --vmax vmax.parquet \\
      --energy energy.parquet --fluctuation kappa.parquet

  # Each analysis with its own options, prefixed with its name:
  chain-analyze many traj.parquet --fluctuation kappa-50.parquet \\
      --fluctuation-tau-us 50 --contacts contacts-late.parquet \\
      --contacts-from-us 15000 --spectrum dct.parquet --spectrum-grain 19 \\
      --velocities vel.parquet --velocities-bins 81";

/// The ids of the arguments every [`Single`] shares through its
/// [`super::Io`]: `many` has one input for all, and `--NAME OUT` is the
/// output.
const IO_IDS: [&str; 2] = ["input", "output"];

/// An analysis' own subcommand's parser: its arguments from an argument
/// list, ready to build.
type Parse = fn(Vec<OsString>) -> std::result::Result<Box<dyn Planned>, clap::Error>;

/// One analysis `many` can run, its argument types erased.
struct Kind {
    name: &'static str,
    /// Its own subcommand's arguments (those of `chain-analyze NAME`).
    command: fn() -> Command,
    /// Its own subcommand's parser, from an argument list.
    parse: Parse,
}

fn kind<S: Single>() -> Kind {
    Kind {
        name: S::NAME,
        command: || S::augment_args(Command::new(S::NAME)),
        parse: |argv| {
            let matches = S::augment_args(Command::new(S::NAME)).try_get_matches_from(argv)?;
            Ok(Box::new(S::from_arg_matches(&matches)?))
        },
    }
}

/// Every analysis with a table, in the order of `chain-analyze --help`.
fn kinds() -> Vec<Kind> {
    use super::*;
    vec![
        kind::<energy::Args>(),
        kind::<ke_density::Args>(),
        kind::<vmax::Args>(),
        kind::<fluctuation::Args>(),
        kind::<velocities::Args>(),
        kind::<contacts::Args>(),
        kind::<forces::Args>(),
        kind::<impulse::Args>(),
        kind::<spectrum::Args>(),
        kind::<walls::Args>(),
        kind::<ergodicity::Args>(),
        kind::<waves::Args>(),
        kind::<lyapunov::Args>(),
        kind::<transmission::Args>(),
    ]
}

/// The analysis' own options (not its input and output), with their long
/// names.
fn own_options(kind: &Kind) -> Vec<(Arg, String)> {
    (kind.command)()
        .get_arguments()
        .filter(|a| !IO_IDS.contains(&a.get_id().as_str()))
        .filter_map(|a| a.get_long().map(|l| (a.clone(), l.to_owned())))
        .collect()
}

/// `--NAME-OPT` for option `--OPT` of analysis `name`.
fn prefixed(name: &str, long: &str) -> String {
    format!("{name}-{long}")
}

/// A parsed analysis' arguments, ready to build once the input is open.
trait Planned {
    fn output(&self) -> &str;
    fn build(&self, ctx: &Context, run: &RunRecord) -> Result<Box<dyn AnyAnalysis>>;
}

impl<S: Single> Planned for S {
    fn output(&self) -> &str {
        &self.io().output
    }
    fn build(&self, ctx: &Context, run: &RunRecord) -> Result<Box<dyn AnyAnalysis>> {
        Ok(Box::new(self.analysis(ctx, run)?))
    }
}

/// The analyses asked for, each with its own subcommand's arguments.
pub struct Args {
    input: String,
    /// In the order of the command line.
    plans: Vec<(&'static str, Box<dyn Planned>)>,
}

/// A copy of `arg` of analysis `name` as `--NAME-OPT`: the same action,
/// values, default and help; present only with `--NAME`.
fn prefixed_arg(name: &'static str, arg: &Arg, long: &str) -> Arg {
    // clap's ids and long names are `&'static str` (without its `string`
    // feature); these are made once per process, when the command line is
    // parsed, a few dozen bytes in all.
    let id: &'static str = Box::leak(prefixed(name, long).into_boxed_str());
    let mut copy = Arg::new(id)
        .long(id)
        .action(arg.get_action().clone())
        .value_parser(arg.get_value_parser().clone())
        .allow_negative_numbers(arg.is_allow_negative_numbers_set())
        .requires(name)
        .help_heading(name);
    if let Some(names) = arg.get_value_names() {
        copy = copy.value_names(names.to_vec());
    }
    if let Some(n) = arg.get_num_args() {
        copy = copy.num_args(n);
    }
    if let Some(help) = arg.get_help() {
        copy = copy.help(help.clone());
    }
    if let Some(help) = arg.get_long_help() {
        copy = copy.long_help(help.clone());
    }
    // Shown in the help; whether the option was given is read from where
    // its value came from (`ValueSource::CommandLine`), so a default is
    // never passed on (the analysis' own parser applies its own).
    if !arg.get_default_values().is_empty() && !matches!(arg.get_action(), ArgAction::SetTrue) {
        copy = copy.default_values(arg.get_default_values().to_vec());
    }
    copy
}

impl clap::Args for Args {
    fn augment_args(cmd: Command) -> Command {
        let mut cmd = cmd.about(ABOUT).after_help(AFTER_HELP).arg(
            Arg::new("input")
                .value_name("IN")
                .required(true)
                .help("The trajectory (Parquet from chain-sim), `-` for stdin"),
        );
        for kind in kinds() {
            let mut output = Arg::new(kind.name)
                .long(kind.name)
                .value_name("OUT")
                .help(format!("Run {} into OUT (`-` for stdout)", kind.name))
                .help_heading(kind.name);
            let mut options = Vec::new();
            for (arg, long) in own_options(&kind) {
                let copy = prefixed_arg(kind.name, &arg, &long);
                // An option the analysis cannot do without (spectrum's
                // --grain) is required with it.
                if arg.is_required_set() {
                    output = output.requires(copy.get_id().clone());
                }
                options.push(copy);
            }
            cmd = cmd.arg(output).args(options);
        }
        cmd
    }
    fn augment_args_for_update(cmd: Command) -> Command {
        Self::augment_args(cmd)
    }
}

impl clap::FromArgMatches for Args {
    fn from_arg_matches(m: &ArgMatches) -> std::result::Result<Self, clap::Error> {
        let given = |id: &str| m.value_source(id) == Some(ValueSource::CommandLine);
        let input: String = m.get_one::<String>("input").cloned().ok_or_else(|| {
            clap::Error::raw(ErrorKind::MissingRequiredArgument, "IN is required")
        })?;
        let mut chosen: Vec<(usize, Kind)> = kinds()
            .into_iter()
            .filter(|k| given(k.name))
            .map(|k| (m.index_of(k.name).unwrap_or(usize::MAX), k))
            .collect();
        if chosen.is_empty() {
            return Err(clap::Error::raw(
                ErrorKind::MissingRequiredArgument,
                "name at least one analysis and its output, e.g. --vmax vmax.parquet\n",
            ));
        }
        chosen.sort_by_key(|(i, _)| *i);
        let mut plans = Vec::with_capacity(chosen.len());
        for (_, kind) in chosen {
            let mut argv: Vec<OsString> = vec![kind.name.into()];
            let options = own_options(&kind);
            for (arg, long) in &options {
                let id = prefixed(kind.name, long);
                if !given(&id) {
                    continue;
                }
                match arg.get_action() {
                    ArgAction::SetTrue | ArgAction::SetFalse => {
                        argv.push(format!("--{long}").into())
                    }
                    // `--OPT=VALUE`: a value that starts with `-` stays a value.
                    _ => {
                        for v in m.get_raw(&id).into_iter().flatten() {
                            let mut a = OsString::from(format!("--{long}="));
                            a.push(v);
                            argv.push(a);
                        }
                    }
                }
            }
            let out = m.get_raw(kind.name).into_iter().flatten().next();
            let mut o = OsString::from("--output=");
            o.push(out.unwrap_or_default());
            argv.push(o);
            argv.extend(["--".into(), input.clone().into()]);
            let longs: Vec<&str> = options.iter().map(|(_, l)| l.as_str()).collect();
            let plan = (kind.parse)(argv).map_err(|e| {
                let line = chain_io::cli::usage_line(&e.render().to_string());
                let kind_of = match e.kind() {
                    ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => ErrorKind::InvalidValue,
                    k => k,
                };
                clap::Error::raw(
                    kind_of,
                    format!("{}\n", with_prefixes(&line, kind.name, &longs)),
                )
            })?;
            plans.push((kind.name, plan));
        }
        Ok(Args { input, plans })
    }
    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> std::result::Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
}

/// `text` (a message of analysis `name`'s own parser) with its options
/// `--OPT` (those in `longs`) named as `many` takes them, `--NAME-OPT`.
fn with_prefixes(text: &str, name: &str, longs: &[&str]) -> String {
    let mut out = String::with_capacity(text.len() + 16);
    let mut rest = text;
    while let Some(at) = rest.find("--") {
        out.push_str(&rest[..at]);
        let after = &rest[at + 2..];
        let end = after
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
            .unwrap_or(after.len());
        let word = &after[..end];
        if longs.contains(&word) {
            out.push_str(&format!("--{}", prefixed(name, word)));
        } else {
            out.push_str("--");
            out.push_str(word);
        }
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

/// An error of analysis `name`'s own checks, in `many`'s terms: an option
/// as `--NAME-OPT`, a problem with the input as that analysis'
/// ([`fanout::tagged`], as the fan-out names its analyses' problems).
fn in_terms_of(name: &str, e: Error) -> Error {
    match e {
        Error::Option { option, problem } => Error::Option {
            option: format!("--{}", prefixed(name, option.trim_start_matches("--"))),
            problem,
        },
        other => fanout::tagged(name, other),
    }
}

impl Args {
    /// The analyses and their options of `argv` (`many`'s command line
    /// without its input: `--vmax OUT --fluctuation OUT
    /// --fluctuation-tau-us 50 …`), for an input named `input`.
    pub fn of_analyses<I, T>(input: &str, argv: I) -> std::result::Result<Args, clap::Error>
    where
        I: IntoIterator<Item = T>,
        T: Into<OsString>,
    {
        let mut all: Vec<OsString> = vec!["many".into()];
        all.extend(argv.into_iter().map(Into::into));
        all.extend(["--".into(), input.into()]);
        // The input is the run's: not an argument here.
        let command = <Args as clap::Args>::augment_args(Command::new("many"))
            .mut_arg("input", |a| a.hide(true))
            .override_usage("--analyze --NAME OUT [--NAME-OPTION VALUE]...");
        let matches = command.try_get_matches_from(all)?;
        <Args as clap::FromArgMatches>::from_arg_matches(&matches)
    }

    /// The outputs, in the order of the command line.
    pub fn outputs(&self) -> impl Iterator<Item = &str> {
        self.plans.iter().map(|(_, p)| p.output())
    }

    /// Refuses two tables for standard output (two would be one unreadable
    /// stream).
    pub fn check_outputs(&self) -> Result<()> {
        let mut to_stdout = self.plans.iter().filter(|(_, p)| p.output() == "-");
        if let (Some((first, _)), Some((second, _))) = (to_stdout.next(), to_stdout.next()) {
            return Err(Error::Option {
                option: format!("--{second}"),
                problem: format!(
                    "`-` (standard output) is already the output of --{first}; \
                     one table at most can go to standard output"
                ),
            });
        }
        Ok(())
    }

    /// Every analysis built over the run of `ctx` and `run` (in the order
    /// of the command line), each with its output.
    fn jobs(
        &self,
        ctx: &Context,
        run: &RunRecord,
    ) -> Result<Vec<(Box<dyn AnyAnalysis>, OutputTarget)>> {
        let mut jobs = Vec::with_capacity(self.plans.len());
        for (name, plan) in &self.plans {
            let analysis = plan.build(ctx, run).map_err(|e| in_terms_of(name, e))?;
            jobs.push((analysis, OutputTarget::parse(plan.output())));
        }
        Ok(jobs)
    }

    /// The analyses over the run of `ctx` and `run`, their outputs opened,
    /// to be fed frame by frame (each analysis checks that it can read a
    /// trajectory with grains, as it checks a file).
    pub fn fan_out(&self, ctx: &Context, run: &RunRecord) -> Result<FanOut> {
        FanOut::create(&ctx.input, self.jobs(ctx, run)?)
    }
}

pub fn run(args: Args) -> Result<()> {
    args.check_outputs()?;
    chain_io::guard::check([&args.input], args.outputs())?;
    let (reader, ctx) = super::open(&args.input)?;
    let jobs = args.jobs(&ctx, reader.run())?;
    fanout::run_to_tables(reader, jobs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_prefixed_options() {
        let longs = ["from-us", "last-fraction", "to-us"];
        assert_eq!(
            with_prefixes(
                "the argument '--from-us <T0>' cannot be used with '--last-fraction <F>'",
                "contacts",
                &longs
            ),
            "the argument '--contacts-from-us <T0>' cannot be used with \
             '--contacts-last-fraction <F>'"
        );
        // Not one of its options: left alone.
        assert_eq!(
            with_prefixes("--output and --to-us", "impulse", &longs),
            "--output and --impulse-to-us"
        );
        assert_eq!(with_prefixes("no option", "x", &longs), "no option");
        let e = in_terms_of(
            "fluctuation",
            Error::Option {
                option: "--tau-us".into(),
                problem: "-1: expected > 0".into(),
            },
        );
        assert_eq!(
            e.to_string(),
            "option --fluctuation-tau-us: -1: expected > 0"
        );
    }

    /// Every analysis' subcommand is registered under its own name, and
    /// every option's action is one that is passed on (a flag or values).
    #[test]
    fn every_kind_is_its_subcommand() {
        let kinds = kinds();
        assert_eq!(kinds.len(), chain_io::tables::ALL.len());
        for (kind, spec) in kinds.iter().zip(chain_io::tables::ALL) {
            assert_eq!(kind.name, spec.name);
            for (arg, long) in own_options(kind) {
                assert!(
                    matches!(
                        arg.get_action(),
                        ArgAction::Set | ArgAction::Append | ArgAction::SetTrue
                    ),
                    "{}: --{long}: {:?}",
                    kind.name,
                    arg.get_action()
                );
            }
        }
        // The command line is consistent (clap's debug checks).
        <Args as clap::Args>::augment_args(Command::new("many")).debug_assert();
    }
}
