//! Where a run's account goes: its lines and its progress, told to a [`Narrator`] the caller
//! passes. The runner prints nothing itself; the command line prints what it hears and draws
//! bars, the Python binding keeps quiet ([`Silent`]), a test keeps the lines ([`Transcript`]).

use std::sync::Mutex;

/// What a run tells as it goes: its lines (what it is doing, its tables, its checks) and
/// the progress of its long loops. Shared by the threads a run trains on.
pub trait Narrator: Sync {
    /// One line of the run's account, or several joined by newlines; `""` is a blank line.
    fn say(&self, text: &str);

    /// Work of `total` units of `unit` (`"episodes"`, `"steps"`) begins: the returned
    /// progress hears how far it has got. By default nobody watches.
    fn progress(&self, total: u64, unit: &str) -> Box<dyn Progress + '_> {
        let _ = (total, unit);
        Box::new(Silent)
    }
}

/// How far one long loop has got, told from any of the run's threads.
pub trait Progress: Sync {
    /// `n` more units are done.
    fn advance(&self, n: u64);

    /// A short note on how it goes (the recent mean return, say), shown beside the count.
    fn note(&self, text: &str) {
        let _ = text;
    }

    /// The loop is over: a bar is taken away.
    fn finish(&self) {}
}

/// Says nothing and shows no progress.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Narrator for Silent {
    fn say(&self, _text: &str) {}
}

impl Progress for Silent {
    fn advance(&self, _n: u64) {}
}

/// Keeps every line said, in order: for a caller that shows them elsewhere, and for tests.
#[derive(Debug, Default)]
pub struct Transcript {
    lines: Mutex<Vec<String>>,
}

impl Transcript {
    /// The lines said so far, joined by newlines.
    pub fn text(&self) -> String {
        self.lines
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .join("\n")
    }
}

impl Narrator for Transcript {
    fn say(&self, text: &str) {
        self.lines
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(text.to_string());
    }
}

/// `say!(narrator, "format {args}")`: tells a narrator one formatted line; `say!(narrator)`
/// a blank one.
#[macro_export]
macro_rules! say {
    ($narrator:expr) => {
        $narrator.say("")
    };
    ($narrator:expr, $($arg:tt)*) => {
        $narrator.say(&format!($($arg)*))
    };
}
pub use crate::say;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_transcript_keeps_the_lines_in_order_and_silence_keeps_none() {
        let transcript = Transcript::default();
        say!(transcript, "trained {} seeds", 3);
        say!(transcript);
        transcript.say("results in x");
        assert_eq!(transcript.text(), "trained 3 seeds\n\nresults in x");
        let silent = Silent;
        say!(silent, "nothing {}", 1);
        silent.progress(10, "steps").advance(3);
    }
}
