//! The exclusive lock on a batch's output while one run or merge writes it: a second one on the
//! same output stops at once, naming the first.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::Write as _;
use std::os::unix::fs::MetadataExt as _;
use std::path::{Path, PathBuf};

use crate::BatchError;

/// The exclusive lock on a batch's output: `OUT.lock`, locked (an advisory `flock`) and holding
/// this process's id, for as long as the value lives. The kernel drops the lock when the process
/// dies, however it dies, so a run killed with SIGKILL leaves nothing that stops `--resume`.
pub struct OutputLock {
    path: PathBuf,
    _file: File,
}

/// The lock file of a batch's output `out`.
pub fn lock_path(out: &Path) -> PathBuf {
    let mut name = out.file_name().map(std::ffi::OsStr::to_os_string).unwrap_or_default();
    name.push(".lock");
    out.with_file_name(name)
}

impl OutputLock {
    /// Takes the lock on `out`, or says who holds it.
    ///
    /// # Errors
    /// [`BatchError::OutputLocked`] when another process holds it; [`BatchError::Io`] when the
    /// lock file cannot be written.
    pub fn take(out: &Path, then: &'static str) -> Result<Self, BatchError> {
        let path = lock_path(out);
        let io = |source| BatchError::Io { what: format!("the lock {}", path.display()), source };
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
                    return Err(BatchError::OutputLocked {
                        out: out.to_path_buf(),
                        lock: path.clone(),
                        holder: pid.map_or_else(|| "a process".to_owned(), |p| format!("pid {p}")),
                        then,
                    });
                }
                Err(TryLockError::Error(e)) => return Err(io(e)),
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
    pub fn remove(&self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Removed while still locked: a run waiting on this file sees it gone and takes anew.
        self.remove();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_taker_is_refused_by_variant_until_the_first_lets_go() {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let out = dir.path().join("results.jsonl");
        let first = OutputLock::take(&out, "wait").expect("a free lock");
        assert_eq!(
            std::fs::read_to_string(lock_path(&out)).expect("the lock file"),
            format!("{}\n", std::process::id())
        );
        let Err(BatchError::OutputLocked { holder, lock, .. }) = OutputLock::take(&out, "wait")
        else {
            panic!("a held lock was taken twice");
        };
        assert_eq!((holder, lock), (format!("pid {}", std::process::id()), lock_path(&out)));
        drop(first);
        assert!(!lock_path(&out).exists(), "the lock file outlived its lock");
        OutputLock::take(&out, "wait").expect("the lock let go");
    }
}
