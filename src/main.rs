//! The `maglev` binary: parses the command line and reports errors with exit code 2 for a
//! user's mistake (1 for an internal failure). All capability lives in the library.

use clap::Parser;

fn main() {
    let cli = maglev_stochastic::cli::Cli::parse();
    match maglev_stochastic::cli::run(cli) {
        Ok(text) => print!("{text}"),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(e.exit_code());
        }
    }
}
