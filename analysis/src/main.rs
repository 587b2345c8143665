//! `puma-analyze`: parse the command line, install the SIGINT and SIGTERM
//! handlers, run the command (the dispatch: `run`), map the outcome to an
//! exit status (the table is in [`puma_analyze::cli`]).
//!
//! The handlers only set [`pumalab::cancel`] (and note the signal): the
//! command stops at its next check, removes its temporary files, and the
//! process exits 130 (SIGINT) or 143 (SIGTERM) with one line saying what
//! was not written. A second signal ends the process at once.

use std::io::Write;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::Arc;

use clap::Parser;
use puma_analyze::cli::{self, Cli, Command};
use puma_analyze::commands::{self, interrupt, is_broken_pipe, Status, EXIT_ERROR};
use signal_hook::consts::{SIGINT, SIGTERM};

/// The first signal received (0: none).
static SIGNAL: AtomicI32 = AtomicI32::new(0);

fn on_signals() -> std::io::Result<()> {
    let again = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        // Runs first: a no-op until the handler below has seen a signal.
        signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, again.clone())?;
        let again = again.clone();
        // SAFETY: the handler only stores into atomics, which is async-signal-safe.
        unsafe {
            signal_hook::low_level::register(sig, move || {
                let _ = SIGNAL.compare_exchange(0, sig, Ordering::Relaxed, Ordering::Relaxed);
                pumalab::cancel::request();
                again.store(true, Ordering::Relaxed);
            })
        }?;
    }
    Ok(())
}

/// Run the parsed command line: each subcommand's `run` with the global flags.
fn run(cli: &Cli) -> anyhow::Result<Status> {
    let ctx = cli.context();
    match &cli.command {
        Command::Info(args) => commands::info::run(args, &ctx),
        Command::Cat(args) => commands::cat::run(args, &ctx),
        Command::Recover(args) => commands::recover::run(args, &ctx),
        Command::Convert(args) => commands::convert::run(args, &ctx),
        Command::Analyze(args) => commands::analyze::run(args, &ctx),
        Command::Export(args) => commands::export::run(args, &ctx),
        Command::Figures(args) => commands::figures::run(args, &ctx),
        Command::Report(args) => commands::report::run(args, &ctx),
        Command::Sweep(args) => commands::sweep::run(args, &ctx),
        Command::Compare(args) => commands::compare::run(args, &ctx),
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { cli::EXIT_USAGE } else { 0 });
        }
    };
    if let Err(e) = on_signals() {
        let _ = writeln!(
            std::io::stderr(),
            "error: installing the signal handlers: {e}"
        );
        return ExitCode::from(EXIT_ERROR);
    }
    let r = run(&cli);
    let sig = SIGNAL.load(Ordering::Relaxed);
    let cancelled = r.as_ref().err().is_some_and(interrupt::is_cancelled);
    if sig != 0 || cancelled {
        let name = if sig == SIGTERM { "SIGTERM" } else { "SIGINT" };
        let line = interrupt::stopped_line(cli.command.output(), name, r.is_ok());
        let _ = writeln!(std::io::stderr(), "{line}");
        return ExitCode::from(if sig == SIGTERM { 143 } else { 130 });
    }
    match r {
        Ok(status) => status.into(),
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            let _ = writeln!(
                std::io::stderr(),
                "error: {}",
                pumalab::error::chain_message(e.chain())
            );
            ExitCode::from(EXIT_ERROR)
        }
    }
}
