//! `porestudy` command-line interface (thin: parse, call the library, report errors).
//!
//! Exit codes: 0 success; 1 runtime failure (a run, the analysis or writing failed);
//! 2 usage error (bad command line: clap's code); 3 input error (invalid study, packing or
//! PSD file, a dataset of a different study specification, a missing dataset or output folder).
mod cli;

fn main() -> std::process::ExitCode {
    match cli::run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", cli::error_text(&e));
            std::process::ExitCode::from(cli::exit_code(&e))
        }
    }
}
