//! Helpers shared by the readers' tests.

#![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

use std::path::{Path, PathBuf};

use crate::grid::{Grid, TerrainError};

pub(crate) fn dir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

pub(crate) fn message(e: &TerrainError) -> String {
    match e {
        TerrainError::Format { message, .. } => message.clone(),
        TerrainError::Io { .. } => panic!("expected a format error, got {e}"),
    }
}

/// The error of a reader that must fail with a format error naming `path`.
pub(crate) fn format_error(path: &Path, r: Result<Grid, TerrainError>) -> String {
    let e = r.err().unwrap_or_else(|| panic!("{} should not load", path.display()));
    assert!(e.to_string().contains(&*path.display().to_string()), "{e} should name the file");
    message(&e)
}

/// Writes `bytes` to `name` in `d`.
pub(crate) fn save(d: &tempfile::TempDir, name: &str, bytes: &[u8]) -> PathBuf {
    let path = d.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}
