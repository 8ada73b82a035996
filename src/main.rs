//! The `uavcj` binary: parse, run, report. Input errors exit with code 2,
//! other failures with code 1.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = uavcj::cli::Cli::parse();
    if cfg!(debug_assertions) && cli.trains() {
        // `cargo run -- sweep …` without --release: say so before any work.
        let args: Vec<String> = std::env::args().skip(1).collect();
        eprintln!(
            "warning: this is an unoptimised debug build; training runs many times slower than \
             in the release build the budgets are set for. Use:\n  cargo run --release -- {}",
            args.join(" ")
        );
    }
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
