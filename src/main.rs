//! The `emu-brake` command line. Exit codes: 0 success, 2 usage, config or input error (message
//! on stderr), 130 a campaign of runs interrupted by a signal, 1 anything else.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    cli::init_tracing();
    match cli::main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if cli::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", cli::chain_once(&e));
            if cli::is_input_error(&e) {
                ExitCode::from(2)
            } else if cli::is_interrupted(&e) {
                ExitCode::from(130)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
