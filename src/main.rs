//! The `bodyfit` command line: a thin layer over the library (`src/cli/`, one file per
//! command, over the operations of `bodyfit::ops`).

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    // Output piped into `head` and the like: end quietly when the reader goes away, as Unix
    // tools do, instead of panicking on the first failed print.
    #[cfg(unix)]
    // SAFETY: resetting a signal's disposition to the default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // Interrupted (Ctrl-C, SIGTERM): remove what is being staged, so that the output
    // directories stay as they were and nothing is left beside them; exit as a shell does
    // for SIGINT. Without the handler the next run would remove the staging directories.
    let _ = ctrlc::set_handler(|| {
        bodyfit::io::output::remove_live_staging();
        std::process::exit(130);
    });
    match cli::run(cli::Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bodyfit: error: {e}");
            ExitCode::FAILURE
        }
    }
}
