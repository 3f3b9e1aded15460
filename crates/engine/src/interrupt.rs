//! Interruption by Ctrl-C (SIGINT) or SIGTERM: the handler only sets a flag; the run loop
//! checks it between steps, writes a checkpoint and stops with exit status 130
//! ([`crate::run::RunError::Interrupted`]).

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Installs the handler for SIGINT, SIGTERM and SIGHUP (the `ctrlc` crate with its
/// `termination` feature). Call once, from the program; a second call is an error.
pub fn install_handler() -> Result<(), String> {
    ctrlc::set_handler(request).map_err(|e| format!("cannot install the signal handler: {e}"))
}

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
