//! Run progress on stderr: a bar on a terminal; without one (piped, `| tee`, CI) a line at
//! least every 5 seconds with the step, simulated time, percent done and an estimate of the
//! time left. The line comes from its own thread, so it keeps coming while the backend is
//! busy with a long chunk of steps.
//!
//! `CALOR_PROGRESS_SECONDS` sets the line interval (seconds, > 0; default 5).

use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Default seconds between progress lines without a terminal.
pub const LINE_INTERVAL_SECONDS: f64 = 5.0;

/// The interval between progress lines: `CALOR_PROGRESS_SECONDS`, else 5 s.
pub fn line_interval() -> Duration {
    std::env::var("CALOR_PROGRESS_SECONDS")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s > 0.0)
        .map_or(Duration::from_secs_f64(LINE_INTERVAL_SECONDS), |s| {
            Duration::from_secs_f64(s.min(1e6))
        })
}

/// Where the run is, shared with the line thread.
struct Shared {
    steps: AtomicU64,
    /// `f64::to_bits` of the simulated time reached.
    time: AtomicU64,
}

enum Mode {
    Off,
    Bar(indicatif::ProgressBar),
    Lines {
        stop: mpsc::Sender<()>,
        thread: std::thread::JoinHandle<()>,
    },
}

pub struct Progress {
    shared: Arc<Shared>,
    mode: Mode,
    end_time: f64,
}

/// One progress line: `NAME: step S/N (P%), t = T of END, E s elapsed, about R s left`.
/// The fraction done is the simulated time's (`t / END`): a moving scene's step shrinks as
/// its limits tighten, so its planned step count `N` is only an estimate; once the run has
/// passed it, `N` is re-estimated from the steps taken and the time reached.
pub fn line(name: &str, steps: u64, total: u64, t: f64, end: f64, elapsed: f64) -> String {
    let frac = fraction(steps, total, t, end);
    let total = estimated_total(steps, total, frac);
    let left = if frac > 0.0 {
        format!("about {:.0} s left", elapsed * (1.0 - frac) / frac)
    } else {
        "time left unknown yet".into()
    };
    format!(
        "{name}: step {steps}/{total} ({:.1}%), t = {t:.4e} of {end:.4e}, {elapsed:.0} s elapsed, {left}",
        100.0 * frac
    )
}

/// The fraction of the run done: simulated time over the end time (steps over the plan
/// before the first step, or for a run without an end time).
fn fraction(steps: u64, total: u64, t: f64, end: f64) -> f64 {
    if end > 0.0 && t > 0.0 {
        (t / end).clamp(0.0, 1.0)
    } else if total > 0 {
        (steps as f64 / total as f64).min(1.0)
    } else {
        1.0
    }
}

/// The planned step count, or once the run has taken more steps than planned, the count the
/// steps so far extrapolate to.
fn estimated_total(steps: u64, total: u64, frac: f64) -> u64 {
    if steps > total && frac > 0.0 {
        ((steps as f64 / frac).ceil() as u64).max(steps)
    } else {
        total
    }
}

impl Progress {
    /// `enabled` false: nothing is shown (library callers, tests, studies).
    pub fn new(enabled: bool, name: &str, total_steps: u64, end_time: f64) -> Progress {
        let shared = Arc::new(Shared {
            steps: AtomicU64::new(0),
            time: AtomicU64::new(0f64.to_bits()),
        });
        let mode = if !enabled {
            Mode::Off
        } else if std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(total_steps);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} {msg} [{bar:40}] {pos}/{len} steps, {eta} left",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            bar.set_message(name.to_string());
            Mode::Bar(bar)
        } else {
            let (stop, rx) = mpsc::channel::<()>();
            let s = shared.clone();
            let name = name.to_string();
            let interval = line_interval();
            let started = Instant::now();
            let thread = std::thread::spawn(move || {
                while let Err(mpsc::RecvTimeoutError::Timeout) = rx.recv_timeout(interval) {
                    eprintln!(
                        "{}",
                        line(
                            &name,
                            s.steps.load(Ordering::Relaxed),
                            total_steps,
                            f64::from_bits(s.time.load(Ordering::Relaxed)),
                            end_time,
                            started.elapsed().as_secs_f64(),
                        )
                    );
                }
            });
            Mode::Lines { stop, thread }
        };
        Progress {
            shared,
            mode,
            end_time,
        }
    }

    /// `steps` steps done in all, simulated time `t` reached.
    pub fn set(&self, steps: u64, t: f64) {
        self.shared.steps.store(steps, Ordering::Relaxed);
        self.shared.time.store(t.to_bits(), Ordering::Relaxed);
        if let Mode::Bar(b) = &self.mode {
            let planned = b.length().unwrap_or(0);
            if steps > planned {
                let frac = fraction(steps, planned, t, self.end_time);
                b.set_length(estimated_total(steps, planned, frac));
            }
            b.set_position(steps);
        }
    }

    /// Clear the bar, or stop the line thread.
    pub fn finish(self) {
        match self.mode {
            Mode::Off => {}
            Mode::Bar(b) => b.finish_and_clear(),
            Mode::Lines { stop, thread } => {
                drop(stop);
                let _ = thread.join();
            }
        }
    }
}
