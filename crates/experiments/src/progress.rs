//! The command line's narrator: a run's lines on standard output, its progress as a bar on
//! a terminal (none when standard error is a file or a pipe).

use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressStyle};

use runner::narrate::{Narrator, Progress};

/// Prints what a run says and draws its progress. A line said while a bar is drawn is
/// printed above the bar.
#[derive(Debug, Default)]
pub struct Terminal {
    /// The bars drawn, the latest last (a handle shares its bar).
    bars: Mutex<Vec<ProgressBar>>,
}

impl Narrator for Terminal {
    fn say(&self, text: &str) {
        let mut bars = self.bars.lock().unwrap_or_else(|e| e.into_inner());
        bars.retain(|b| !b.is_finished());
        match bars.last() {
            Some(bar) if !bar.is_hidden() => bar.println(text),
            _ => println!("{text}"),
        }
    }

    fn progress(&self, total: u64, unit: &str) -> Box<dyn Progress + '_> {
        let bar = bar(total, unit);
        self.bars
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(bar.clone());
        Box::new(Bar(bar))
    }
}

/// A progress bar over `total` units of `unit`, hidden when stderr is not a terminal.
fn bar(total: u64, unit: &str) -> ProgressBar {
    let bar = ProgressBar::new(total);
    let template = format!("{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit}, {{msg}}");
    bar.set_style(
        ProgressStyle::with_template(&template)
            .expect("the template is valid")
            .progress_chars("=> "),
    );
    bar
}

/// One loop's bar.
struct Bar(ProgressBar);

impl Progress for Bar {
    fn advance(&self, n: u64) {
        self.0.inc(n);
    }

    fn note(&self, text: &str) {
        self.0.set_message(text.to_string());
    }

    fn finish(&self) {
        self.0.finish_and_clear();
    }
}
