//! The `uavcj` binary: parse, run, report. Input errors exit with code 2,
//! other failures with code 1.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = match uavcj::cli::Cli::try_parse() {
        Ok(cli) => cli,
        // Help and version print as clap formats them; a parse error is one
        // line (clap's message without its usage block) and where the help
        // is, exit 2.
        Err(e) if !e.use_stderr() => e.exit(),
        Err(e) => {
            let rendered = e.render().to_string();
            // The message without clap's usage block and help pointer.
            let first = rendered
                .lines()
                .take_while(|l| !l.starts_with("Usage:"))
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
                .collect::<Vec<_>>()
                .join(" ");
            let sub: Vec<String> = std::env::args()
                .skip(1)
                .take_while(|a| !a.starts_with('-'))
                .take(1)
                .collect();
            let sub = sub
                .first()
                .filter(|_| e.kind() != clap::error::ErrorKind::InvalidSubcommand);
            uavcj::fsio::note_line(&format!(
                "{first} (see `uavcj {}--help`)",
                sub.map_or(String::new(), |s| format!("{s} "))
            ));
            return ExitCode::from(2);
        }
    };
    if cfg!(debug_assertions) && cli.trains() {
        // `cargo run -- sweep …` without --release: say so before any work.
        let args: Vec<String> = std::env::args().skip(1).collect();
        uavcj::fsio::note_line(&format!(
            "warning: this is an unoptimised debug build; training runs many times slower than \
             in the release build the budgets are set for. Use:\n  cargo run --release -- {}",
            args.join(" ")
        ));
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
            uavcj::fsio::note_line(&message);
            ExitCode::from(if err.is_input() { 2 } else { 1 })
        }
    }
}
