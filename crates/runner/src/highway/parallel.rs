//! Seeds trained in parallel that stop together: once one seed fails (a full disk, say),
//! no other seed starts, and the running ones stop at their next episode end, so the
//! run reports the failure at once instead of after every other seed's own attempt.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Result;

use crate::train::{EpisodeEnd, EpisodeRecord, TrainObserver};

/// The error of a seed stopped because another one failed.
#[derive(Debug)]
pub struct AnotherSeedFailed;

impl std::fmt::Display for AnotherSeedFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("stopped: another seed of the run failed")
    }
}

impl std::error::Error for AnotherSeedFailed {}

/// Set once a seed has failed; seeds still training read it at each episode end.
#[derive(Debug, Default)]
pub struct Failed(AtomicBool);

impl Failed {
    /// Whether a seed has failed.
    pub fn is_set(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    fn set(&self) {
        self.0.store(true, Ordering::Relaxed)
    }
}

/// An observer that passes everything on to `inner` and, at an episode end after another
/// seed failed, stops the training with [`AnotherSeedFailed`].
#[derive(Debug)]
pub struct UnlessFailed<'a, O> {
    /// The observer it passes everything on to.
    pub inner: O,
    /// The run's failure flag.
    pub failed: &'a Failed,
}

impl<O: TrainObserver> TrainObserver for UnlessFailed<'_, O> {
    fn resumed(&mut self, seed: u64, step: u64, episodes: &[EpisodeRecord]) {
        self.inner.resumed(seed, step, episodes)
    }
    fn episode(&mut self, end: &EpisodeEnd<'_>) -> Result<()> {
        if self.failed.is_set() {
            return Err(AnotherSeedFailed.into());
        }
        self.inner.episode(end)
    }
    fn steps(&mut self, seed: u64, n: u64) {
        self.inner.steps(seed, n)
    }
    fn validated(&mut self, seed: u64, step: u64, score: f64) -> Result<()> {
        self.inner.validated(seed, step, score)
    }
    fn checkpoint(&mut self, seed: u64, step: u64, dir: &std::path::Path) -> Result<()> {
        self.inner.checkpoint(seed, step, dir)
    }
}

/// Trains every seed with `train_one` on `threads` threads, each taking the next seed
/// (from the end of `seeds`) as it becomes free. Returns the results in the order they
/// came, or the first failure: once a seed fails, no other starts, and `train_one` is to
/// stop a running one when the flag it is given is set (an [`UnlessFailed`] does).
pub fn train_seeds<T: Send>(
    seeds: &[u64],
    threads: usize,
    train_one: impl Fn(u64, &Failed) -> Result<T> + Sync,
) -> Result<Vec<T>> {
    let queue = Mutex::new(seeds.to_vec());
    let results = Mutex::new(Vec::new());
    let failed = Failed::default();
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1) {
            scope.spawn(|| {
                loop {
                    if failed.is_set() {
                        break;
                    }
                    // The guard must drop before training: a `while let` on the lock
                    // would hold it through the loop body and run the seeds one by one.
                    let next = queue
                        .lock()
                        .expect("no panics while holding the lock")
                        .pop();
                    let Some(seed) = next else { break };
                    let result = train_one(seed, &failed);
                    let error = result.is_err();
                    results
                        .lock()
                        .expect("no panics while holding the lock")
                        .push(result);
                    if error {
                        failed.set();
                    }
                }
            });
        }
    });
    let results = results.into_inner().expect("threads joined");
    // The first failure that is not a seed stopped because of another.
    let mut stopped = None;
    let mut done = Vec::new();
    for result in results {
        match result {
            Ok(t) => done.push(t),
            Err(e) if e.chain().any(|c| c.is::<AnotherSeedFailed>()) => stopped = Some(e),
            Err(e) => return Err(e),
        }
    }
    match stopped {
        Some(e) => Err(e),
        None => Ok(done),
    }
}

/// Runs jobs `0..jobs` on `threads` threads, each thread taking the next job not yet
/// taken; the results in job order, or the first job's error (a panicked thread is an
/// error too).
pub(crate) fn map_on_threads<T: Send>(
    jobs: usize,
    threads: usize,
    job: impl Fn(usize) -> Result<T> + Sync,
) -> Result<Vec<T>> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let per_thread = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads.clamp(1, jobs.max(1)))
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= jobs {
                            return done;
                        }
                        done.push((i, job(i)));
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .map_err(|_| anyhow::anyhow!("a worker thread panicked"))
            })
            .collect::<Result<Vec<_>>>()
    })?;
    let mut results: Vec<(usize, Result<T>)> = per_thread.into_iter().flatten().collect();
    results.sort_by_key(|(i, _)| *i);
    results.into_iter().map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mapped_jobs_come_back_in_order_on_any_number_of_threads() {
        for threads in [1, 2, 5] {
            let out = map_on_threads(7, threads, |i| Ok(i * i)).unwrap();
            assert_eq!(out, vec![0, 1, 4, 9, 16, 25, 36]);
        }
        assert!(
            map_on_threads(0, 2, Ok::<usize, anyhow::Error>)
                .unwrap()
                .is_empty()
        );
        let err = map_on_threads(4, 2, |i| {
            if i == 2 {
                anyhow::bail!("job {i} failed")
            }
            Ok(i)
        })
        .unwrap_err();
        assert_eq!(err.to_string(), "job 2 failed");
    }

    #[test]
    fn no_seed_starts_after_one_failed() {
        let started = Mutex::new(Vec::new());
        let result = train_seeds(&[0, 1, 2, 3], 1, |seed, _| {
            started.lock().unwrap().push(seed);
            if seed == 2 {
                anyhow::bail!("seed {seed}: no space left");
            }
            Ok(seed)
        });
        assert_eq!(result.unwrap_err().to_string(), "seed 2: no space left");
        // Taken from the end: 3, then 2, which fails; 1 and 0 never start.
        assert_eq!(*started.lock().unwrap(), [3, 2]);
    }

    #[test]
    fn a_running_seed_stops_and_the_first_failure_is_the_result() {
        // Seed 1 is taken first and fails; seed 0, if it started at all, trains until
        // its episode end sees the flag, and its error is not the run's.
        let result: Result<Vec<()>> = train_seeds(&[0, 1], 2, |seed, failed| {
            if seed == 1 {
                anyhow::bail!("seed 1: read-only file system");
            }
            while !failed.is_set() {
                std::thread::yield_now();
            }
            Err(AnotherSeedFailed.into())
        });
        let error = result.unwrap_err();
        assert_eq!(error.to_string(), "seed 1: read-only file system");
    }

    #[test]
    fn every_seed_trains_when_none_fails() {
        let mut done = train_seeds(&[0, 1, 2, 3, 4], 2, |seed, _| Ok(seed * 10)).unwrap();
        done.sort();
        assert_eq!(done, [0, 10, 20, 30, 40]);
    }
}
