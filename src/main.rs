//! The `maglev` binary: parses the command line and reports errors with exit code 2 for a
//! user's mistake (1 for an internal failure). All capability lives in the library.

use clap::Parser;

fn main() {
    // Without the handler (it fails only where no thread can be started) an interrupted command
    // leaves its temporaries to the next command's stale clean-up.
    let _ = maglev_stochastic::output::cleanup::install_signal_handler();
    let cli = maglev_stochastic::cli::Cli::parse();
    match maglev_stochastic::cli::run(cli) {
        Ok(text) => print!("{text}"),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(e.exit_code());
        }
    }
}
