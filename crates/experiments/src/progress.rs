//! Progress on long work: a bar on a terminal, nothing when the output is a file or a pipe.

use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar over `total` units of `unit`, hidden when stderr is not a terminal.
pub fn bar(total: u64, unit: &str) -> ProgressBar {
    let bar = ProgressBar::new(total);
    let template = format!("{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit} {{msg}}");
    bar.set_style(
        ProgressStyle::with_template(&template)
            .expect("the template is valid")
            .progress_chars("=> "),
    );
    bar
}

/// How many recent episodes the training message averages.
#[cfg(feature = "full")]
const RECENT_EPISODES: usize = 50;

/// Training progress shared by the seeds' threads: a bar over all their steps, with the
/// episode count, the mean return of the recent episodes and the step rate.
#[cfg(feature = "full")]
#[derive(Debug)]
pub struct TrainProgress {
    bar: ProgressBar,
    recent: std::sync::Mutex<(u64, std::collections::VecDeque<f64>)>,
}

#[cfg(feature = "full")]
impl TrainProgress {
    /// A bar over `total_steps` steps, hidden when stderr is not a terminal.
    pub fn new(total_steps: u64) -> Self {
        let bar = ProgressBar::new(total_steps);
        bar.set_style(
            ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} steps, {msg}")
                .expect("the template is valid")
                .progress_chars("=> "),
        );
        TrainProgress {
            bar,
            recent: Default::default(),
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// The seeds' threads share one bar, each through its own reference.
#[cfg(feature = "full")]
impl crate::train::TrainObserver for &TrainProgress {
    /// Counts the steps and episodes a resumed seed had already done.
    fn resumed(&mut self, _seed: u64, step: u64, episodes: &[crate::train::EpisodeRecord]) {
        self.bar.inc(step);
        let mut recent = self
            .recent
            .lock()
            .expect("no panics while holding the lock");
        recent.0 += episodes.len() as u64;
        self.bar.reset_eta();
    }

    /// Counts a finished episode and its steps, and shows the recent mean return.
    fn episode(&mut self, end: &crate::train::EpisodeEnd<'_>) -> anyhow::Result<()> {
        self.bar.inc(end.record.length);
        let mut recent = self
            .recent
            .lock()
            .expect("no panics while holding the lock");
        recent.0 += 1;
        recent.1.push_back(end.record.ret);
        if recent.1.len() > RECENT_EPISODES {
            recent.1.pop_front();
        }
        let mean = recent.1.iter().sum::<f64>() / recent.1.len() as f64;
        self.bar.set_message(format!(
            "{:.0} steps/s, {} episodes, recent return {mean:.2}",
            self.bar.per_sec(),
            recent.0
        ));
        Ok(())
    }

    /// Counts the steps of an episode the budget cut short.
    fn steps(&mut self, _seed: u64, n: u64) {
        self.bar.inc(n);
    }
}
