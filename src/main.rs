//! The `photonet` binary: parse the arguments, run, turn an error into a message and an exit code.

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = photonet::cli::Cli::parse();
    match photonet::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", photonet::cli::error_text(&e));
            ExitCode::FAILURE
        }
    }
}
