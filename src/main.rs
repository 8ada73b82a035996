//! The `uavcj` binary: parse, run, report. Input errors exit with code 2,
//! other failures with code 1.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = uavcj::cli::Cli::parse();
    match uavcj::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            let mut message = format!("error: {err}");
            let mut source = std::error::Error::source(&err);
            while let Some(cause) = source {
                let cause_text = cause.to_string();
                // Some messages already include their cause; say it once.
                if !message.contains(&cause_text) {
                    message.push_str(&format!("\n  caused by: {cause_text}"));
                }
                source = cause.source();
            }
            eprintln!("{message}");
            ExitCode::from(if err.is_input() { 2 } else { 1 })
        }
    }
}
