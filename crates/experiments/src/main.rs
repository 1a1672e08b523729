//! The command-line runner behind `cargo xtask`: `reproduce`, `golden` and `evaluate`.

use std::process::ExitCode;

fn main() -> ExitCode {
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
    match cli.command.run() {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(err) => {
            eprintln!("error: {}", experiments::cli::error_line(&err));
            ExitCode::from(2)
        }
    }
}
