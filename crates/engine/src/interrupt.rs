//! Interruption between steps: a program's signal handler (Ctrl-C, SIGTERM) calls [`request`];
//! the run loop checks [`requested`] between steps, writes a checkpoint and stops with exit
//! status 130 ([`crate::run::RunError::Interrupted`]). The engine installs no handler itself.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Asks the running simulation to stop at the end of the current step.
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// True once a stop was asked for.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// Clears the request (for a library user that runs again after an interruption).
pub fn clear() {
    REQUESTED.store(false, Ordering::SeqCst);
}
