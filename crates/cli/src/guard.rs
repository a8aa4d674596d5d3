//! SIGINT or SIGTERM caught, so a batch stops between two lines, never inside one (the output's
//! lock is `saltus_batch::OutputLock`).

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// SIGINT and SIGTERM, caught: the number of the first one that arrived, 0 while none has.
pub(crate) struct Signals {
    caught: Arc<AtomicUsize>,
    ids: Vec<signal_hook::SigId>,
}

impl Signals {
    /// Catches SIGINT and SIGTERM until the value is dropped.
    ///
    /// # Errors
    /// When a handler cannot be installed.
    pub(crate) fn catch() -> anyhow::Result<Self> {
        let caught = Arc::new(AtomicUsize::new(0));
        let mut ids = Vec::new();
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            let n = usize::try_from(sig).unwrap_or(0);
            ids.push(
                signal_hook::flag::register_usize(sig, Arc::clone(&caught), n)
                    .map_err(|e| crate::Internal(format!("cannot catch signal {sig}: {e}")))?,
            );
        }
        Ok(Self { caught, ids })
    }

    /// The signal caught, if any.
    pub(crate) fn caught(&self) -> Option<usize> {
        Some(self.caught.load(Ordering::SeqCst)).filter(|&s| s != 0)
    }
}

impl Drop for Signals {
    fn drop(&mut self) {
        for id in self.ids.drain(..) {
            signal_hook::low_level::unregister(id);
        }
    }
}

/// The name of a signal this module catches.
pub(crate) fn signal_name(sig: usize) -> &'static str {
    match i32::try_from(sig) {
        Ok(signal_hook::consts::SIGINT) => "SIGINT",
        Ok(signal_hook::consts::SIGTERM) => "SIGTERM",
        _ => "a signal",
    }
}
