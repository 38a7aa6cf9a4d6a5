//! The `stancekit` binary: everything is in the library ([`stancekit_cli::run`]).

use std::process::ExitCode;

fn main() -> ExitCode {
    ExitCode::from(stancekit_cli::run(std::env::args_os()))
}
