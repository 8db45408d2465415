//! The `miro-rl` command line, as a library so that it can be tested: [`args`] parses and
//! checks the command line, [`commands`] does the work, [`plot`] draws the paper's figures as
//! SVG and [`render`] turns them into PNG. `main.rs` only calls [`run`].

pub mod args;
pub mod commands;
pub mod error;
pub mod plot;
pub mod render;

use std::ffi::OsString;
use std::io::{IsTerminal, Write};
use std::process::ExitCode;

pub use args::Args;
pub use commands::sweep::{sweep, Tally};
pub use error::{CliError, ErrorKind};

/// Runs checked arguments, writing the report to `io.out`.
pub fn execute(args: &Args, io: &mut commands::Io<'_>) -> error::Result<()> {
    match args {
        Args::TrainEnergy(a) => commands::energy::run(a, io),
        Args::SweepEnergy(a) => commands::sweep::run(a, io),
        Args::SimulateEngagement(a) => commands::engagement::run(a, io),
        Args::Inspect(a) => commands::inspect::run(a, io),
        Args::Sound(a) => commands::sound::run(a, io),
        Args::Face(a) => commands::face::run(a, io),
        Args::Ball(a) => commands::ball::run(a, io),
    }
}

/// The whole program: parse, check, run, and map any error to `miro-rl: <message>` on stderr
/// and an exit code (2: usage, config or table errors; 1: anything else, a bug included).
pub fn run<I, T>(argv: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let args = match Args::parse(argv) {
        Ok(Ok(args)) => args,
        Ok(Err(e)) => return report(&e),
        Err(clap_err) => {
            // Help and version go to stdout with success; real errors to stderr with code 2.
            let _ = clap_err.print();
            return if clap_err.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    let stdout = std::io::stdout();
    let stderr = std::io::stderr();
    let progress = stderr.is_terminal();
    let mut out = stdout.lock();
    // Stderr stays unlocked: a worker thread's panic message must be able to get through.
    let mut err = stderr;
    let mut io = commands::Io { out: &mut out, err: &mut err, progress };
    // A bug must not surface as a backtrace: report it like any error, with exit code 1.
    std::panic::set_hook(Box::new(|info| {
        let _ = writeln!(std::io::stderr(), "miro-rl: internal error: {info}");
    }));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| execute(&args, &mut io)));
    match result {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => report(&e),
        Err(_) => ExitCode::from(1),
    }
}

fn report(e: &CliError) -> ExitCode {
    if e.kind != ErrorKind::BrokenPipe {
        let _ = writeln!(std::io::stderr(), "miro-rl: {}", e.message);
    }
    e.exit_code()
}
