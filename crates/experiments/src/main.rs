//! The command-line runner behind `cargo xtask`: `reproduce`, `golden` and `evaluate`.

use std::process::ExitCode;

/// Prints the libraries' warnings (a file loaded without a checksum, say) to standard
/// error as `warning: ...`, as the runner's own errors are; quieter records are dropped.
struct StderrLogger;

impl log::Log for StderrLogger {
    fn enabled(&self, metadata: &log::Metadata<'_>) -> bool {
        metadata.level() <= log::Level::Warn
    }

    fn log(&self, record: &log::Record<'_>) {
        if self.enabled(record.metadata()) {
            let level = match record.level() {
                log::Level::Error => "error",
                _ => "warning",
            };
            eprintln!("{level}: {}", record.args());
        }
    }

    fn flush(&self) {}
}

fn main() -> ExitCode {
    // The only logger this process installs, so this cannot fail.
    if log::set_logger(&StderrLogger).is_ok() {
        log::set_max_level(log::LevelFilter::Warn);
    }
    let cli = match experiments::cli::parse(std::env::args().collect()) {
        Ok(cli) => cli,
        Err(refusal) if refusal.code == 0 => {
            print!("{}", refusal.text);
            return ExitCode::SUCCESS;
        }
        Err(refusal) => {
            eprintln!("{}", refusal.text.trim_end());
            return ExitCode::from(refusal.code);
        }
    };
    match cli.command.run(&experiments::progress::Terminal::default()) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(err) => {
            eprintln!("error: {}", experiments::cli::error_line(&err));
            ExitCode::from(2)
        }
    }
}
