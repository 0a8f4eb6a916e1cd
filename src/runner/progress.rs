//! Progress reporting: an indicatif bar with ETA on a terminal, plain periodic lines otherwise.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How to show progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProgressMode {
    /// A bar on a terminal, plain lines otherwise.
    Auto,
    /// Plain lines every 10 s (and at the end).
    Plain,
    /// Nothing but failures.
    Quiet,
}

pub(super) struct Progress {
    bar: Option<ProgressBar>,
    plain: bool,
    total: usize,
    state: Mutex<(usize, Instant)>,
    start: Instant,
}

impl Progress {
    pub fn new(mode: ProgressMode, total: usize, skipped: usize) -> Self {
        let term = std::io::stderr().is_terminal();
        let bar = (mode == ProgressMode::Auto && term && total > 0).then(|| {
            let b = ProgressBar::new(total as u64);
            if let Ok(style) = ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} runs (ETA {eta}) {msg}",
            ) {
                b.set_style(style);
            }
            b.enable_steady_tick(Duration::from_millis(200));
            b
        });
        let plain = mode == ProgressMode::Plain || (mode == ProgressMode::Auto && !term);
        if mode != ProgressMode::Quiet {
            eprintln!("runs: {total} to do, {skipped} already done");
        }
        Self {
            bar,
            plain,
            total,
            state: Mutex::new((0, Instant::now())),
            start: Instant::now(),
        }
    }

    pub fn inc(&self, run_id: &str) {
        if let Some(b) = &self.bar {
            b.set_message(run_id.to_string());
            b.inc(1);
        }
        if let Ok(mut s) = self.state.lock() {
            s.0 += 1;
            if self.plain && (s.1.elapsed() >= Duration::from_secs(10) || s.0 == self.total) {
                let el = self.start.elapsed().as_secs_f64();
                let eta = if s.0 > 0 {
                    el / s.0 as f64 * (self.total - s.0) as f64
                } else {
                    0.0
                };
                eprintln!(
                    "progress: {}/{} runs, {el:.1} s elapsed, ETA {eta:.0} s",
                    s.0, self.total
                );
                s.1 = Instant::now();
            }
        }
    }

    pub fn fail(&self, run_id: &str, msg: &str) {
        let line = format!("run {run_id} failed: {msg}");
        match &self.bar {
            Some(b) => b.println(line),
            None => eprintln!("{line}"),
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
