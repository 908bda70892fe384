//! The `tessera` command line: arguments ([`args`]), commands ([`commands`]), progress bars
//! ([`progress`]) and exit codes. The only module that prints or picks an exit code.
//!
//! Exit codes: 0 success; 1 internal failure (a solver failed, an output could not be written);
//! 2 bad input or arguments (unreadable or invalid input file, option out of range); 3 a batch in
//! which some inputs failed (the others were done); 130 interrupted (Ctrl-C: the output folders
//! keep their previous sets).

pub mod args;
pub mod batch;
pub mod commands;
pub mod progress;

use std::process::ExitCode;

use crate::io::import::ImportError;
use crate::pipeline::PipelineError;

/// Exit code: bad input or arguments.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code: internal failure.
pub const EXIT_INTERNAL: u8 = 1;
/// Exit code: interrupted by Ctrl-C (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: u8 = 130;

/// A failed command.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Pipeline(#[from] PipelineError),
    #[error("{0}")]
    Output(String),
    #[error("internal error: {0}")]
    Internal(String),
}

impl From<args::ArgError> for CliError {
    fn from(e: args::ArgError) -> Self {
        Self::Usage(e.0)
    }
}

impl From<ImportError> for CliError {
    fn from(e: ImportError) -> Self {
        Self::Pipeline(e.into())
    }
}

impl CliError {
    /// The process exit code for this failure.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Usage(_) => EXIT_BAD_INPUT,
            Self::Pipeline(e) if e.is_user_error() => EXIT_BAD_INPUT,
            _ => EXIT_INTERNAL,
        }
    }
}

/// Runs the command line.
pub fn main() -> ExitCode {
    use clap::{CommandFactory, FromArgMatches};
    let parsed = args::Cli::command().try_get_matches().and_then(|m| args::Cli::from_arg_matches(&m).map(|c| (c, m)));
    let (cli, matches) = match parsed {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { EXIT_BAD_INPUT } else { 0 });
        }
    };
    // Ctrl-C: the sets being written are dropped, every output folder keeps its previous set
    let _ = ctrlc::set_handler(|| {
        crate::io::export::staged::remove_live();
        eprintln!("\ntessera: interrupted; the output folders keep their previous sets");
        std::process::exit(EXIT_INTERRUPTED.into());
    });
    // with a config file, only the flags given on the command line override it
    let explicit = |with_config: bool| -> args::Given {
        let Some((_, sub)) = matches.subcommand() else { return args::Given::all() };
        let ids = sub
            .ids()
            .filter(|id| sub.value_source(id.as_str()) == Some(clap::parser::ValueSource::CommandLine))
            .map(|id| id.as_str().to_string())
            .collect();
        args::Given { config: with_config, ids }
    };
    if let args::Command::Batch(a) = &cli.command {
        return match batch::batch_command(a, &explicit(a.stages.config.is_some())) {
            Ok(code) => ExitCode::from(code),
            Err(e) => {
                eprintln!("tessera: error: {e}");
                ExitCode::from(e.exit_code())
            }
        };
    }
    let result = match &cli.command {
        args::Command::Panelize(a) => commands::panelize_command(a, &explicit(a.stages.config.is_some())),
        args::Command::Sweep(a) => commands::sweep_command(a, &explicit(a.stages.config.is_some())),
        args::Command::Config(a) => commands::config_command(a),
        args::Command::Info(a) => commands::info_command(a),
        args::Command::Convert(a) => commands::convert_command(a),
        args::Command::Batch(_) => unreachable!("handled above"),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("tessera: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
