//! Stopping a run cleanly on SIGINT, SIGTERM or SIGHUP: the handler only records the signal;
//! the driver sees it between advances (each step on the CPU, each submission of up to 256
//! steps on the GPU), finishes the steps in flight, writes the outputs of
//! the time reached and exits with 128 + the signal number. A second signal ends the process
//! at once (exit 128 + signal), for a run that must not wait.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use crate::error::{Error, Result};

/// A stop request: the number of the signal that asked for it, 0 while none has.
#[derive(Clone, Debug, Default)]
pub struct Stop {
    signal: Arc<AtomicUsize>,
}

/// The signals a run stops on.
#[cfg(unix)]
const SIGNALS: &[i32] = &[
    signal_hook::consts::SIGINT,
    signal_hook::consts::SIGTERM,
    signal_hook::consts::SIGHUP,
];
#[cfg(not(unix))]
const SIGNALS: &[i32] = &[signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM];

impl Stop {
    /// A stop nobody but [`Stop::request`] can trigger (library use, tests).
    pub fn new() -> Stop {
        Stop::default()
    }

    /// Installs the handlers for SIGINT, SIGTERM (and SIGHUP on Unix).
    pub fn install() -> Result<Stop> {
        let stop = Stop::new();
        let seen = Arc::new(AtomicBool::new(false));
        let fail = |source: std::io::Error| Error::Io {
            path: "signal handlers (SIGINT, SIGTERM)".into(),
            source,
        };
        for &sig in SIGNALS {
            // Handlers run in registration order: the shutdown fires only when an earlier
            // signal already set `seen`, i.e. on the second one.
            signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&seen))
                .map_err(fail)?;
            signal_hook::flag::register(sig, Arc::clone(&seen)).map_err(fail)?;
            signal_hook::flag::register_usize(sig, Arc::clone(&stop.signal), sig as usize)
                .map_err(fail)?;
        }
        Ok(stop)
    }

    /// Ask for a stop as if `signal` had arrived.
    pub fn request(&self, signal: i32) {
        self.signal.store(signal as usize, Ordering::SeqCst);
    }

    /// The signal that asked to stop, if any.
    pub fn requested(&self) -> Option<i32> {
        match self.signal.load(Ordering::SeqCst) {
            0 => None,
            s => Some(s as i32),
        }
    }
}

/// `SIGINT`, `SIGTERM`, ... for a message.
pub fn signal_name(signal: i32) -> String {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        match signal {
            SIGINT => return "SIGINT".into(),
            SIGTERM => return "SIGTERM".into(),
            SIGHUP => return "SIGHUP".into(),
            _ => {}
        }
    }
    format!("signal {signal}")
}
