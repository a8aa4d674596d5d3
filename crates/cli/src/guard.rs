//! What keeps a batch's output whole against the world: an exclusive lock on it while one run
//! writes (a second run on the same output stops at once), and SIGINT or SIGTERM caught so a
//! run stops between two lines, never inside one.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::Write as _;
use std::os::unix::fs::MetadataExt as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Another run holds the lock on the output.
#[derive(Debug, thiserror::Error)]
#[error(
    "{out} is being written by another saltus batch or merge ({holder}, which holds the lock \
     {lock}): {then}"
)]
pub(crate) struct Held {
    out: String,
    lock: String,
    holder: String,
    /// What to do about it.
    then: &'static str,
}

/// The exclusive lock on a batch's output: `OUT.lock`, locked (an advisory `flock`) and holding
/// this process's id, for as long as the value lives. The kernel drops the lock when the process
/// dies, however it dies, so a run killed with SIGKILL leaves nothing that stops `--resume`.
pub(crate) struct OutputLock {
    path: PathBuf,
    _file: File,
}

/// The lock file of a batch's output `out`.
pub(crate) fn lock_path(out: &Path) -> PathBuf {
    let mut name = out.file_name().map(std::ffi::OsStr::to_os_string).unwrap_or_default();
    name.push(".lock");
    out.with_file_name(name)
}

impl OutputLock {
    /// Takes the lock on `out`, or says who holds it.
    ///
    /// # Errors
    /// [`Held`] when another process holds it; an [`crate::Io`] error when the lock file cannot
    /// be written.
    pub(crate) fn take(out: &Path, then: &'static str) -> anyhow::Result<Self> {
        let path = lock_path(out);
        let io = |source| crate::Io { what: format!("the lock {}", path.display()), source };
        loop {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(io)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    let pid = std::fs::read_to_string(&path)
                        .ok()
                        .and_then(|t| t.trim().parse::<u32>().ok());
                    return Err(Held {
                        out: out.display().to_string(),
                        lock: path.display().to_string(),
                        holder: pid.map_or_else(|| "a process".to_owned(), |p| format!("pid {p}")),
                        then,
                    }
                    .into());
                }
                Err(TryLockError::Error(e)) => return Err(io(e).into()),
            }
            // A holder that finished removes its lock file; if it did so after this process
            // opened it, the lock just taken is on a file no other run will see: take again.
            let here = std::fs::metadata(&path).ok();
            let mine = file.metadata().map_err(io)?;
            if here.is_none_or(|h| (h.dev(), h.ino()) != (mine.dev(), mine.ino())) {
                continue;
            }
            file.set_len(0)
                .and_then(|()| file.write_all(format!("{}\n", std::process::id()).as_bytes()))
                .map_err(io)?;
            return Ok(Self { path, _file: file });
        }
    }

    /// Removes the lock file (the lock itself goes with the process or the value).
    pub(crate) fn remove(&self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Removed while still locked: a run waiting on this file sees it gone and takes anew.
        self.remove();
    }
}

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
