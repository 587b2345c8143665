//! `puma-analyze`: parse the command line, run, map the outcome to an exit
//! status (the table is in [`puma_analyze::cli`]).

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;
use puma_analyze::cli::{self, Cli};

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { cli::EXIT_USAGE } else { 0 });
        }
    };
    match cli::run(&cli) {
        Ok(status) => status.into(),
        Err(e) if cli::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            let _ = writeln!(
                std::io::stderr(),
                "error: {}",
                pumalab::error::chain_message(e.chain())
            );
            ExitCode::from(cli::EXIT_ERROR)
        }
    }
}
