//! `--rrd`, `--mcap` and `--spawn`: the recordings of `saltus plan` and `saltus run`.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, bail};
use saltus_record::{RecordError, RecordOptions, RecordedMission, Recording};

/// Recording flags.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct RecordArgs {
    /// Write a rerun recording here.
    #[arg(long, value_name = "FILE.rrd")]
    pub rrd: Option<PathBuf>,
    /// Write an MCAP recording (for Foxglove) here.
    #[arg(long, value_name = "FILE.mcap")]
    pub mcap: Option<PathBuf>,
    /// Open the rerun viewer on the .rrd once written (the `rerun` program must be on PATH).
    #[arg(long)]
    pub spawn: bool,
}

impl RecordArgs {
    /// Whether any recording is asked for.
    pub fn wants_any(&self) -> bool {
        self.rrd.is_some() || self.mcap.is_some() || self.spawn
    }
}

/// The `rerun` viewer on PATH.
///
/// # Errors
/// When there is none, with how to get one.
pub fn viewer() -> anyhow::Result<PathBuf> {
    let name = if cfg!(windows) { "rerun.exe" } else { "rerun" };
    let found = std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).map(|d| d.join(name)).collect::<Vec<_>>())
        .unwrap_or_default()
        .into_iter()
        .find(|p| is_executable(p));
    match found {
        Some(p) => Ok(p),
        None => bail!(
            "--spawn opens the rerun viewer, but `rerun` is not on PATH; install the viewer of \
             the same version with `pip install rerun-sdk==0.36.3` (or `cargo install rerun-cli \
             --version 0.36.3 --locked`), or leave out --spawn and open the .rrd later with \
             `rerun FILE.rrd`"
        ),
    }
}

fn is_executable(p: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        p.metadata().is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
    }
    #[cfg(not(unix))]
    {
        p.is_file()
    }
}

/// Where the .rrd goes with `--spawn` and no `--rrd`: the temporary directory.
pub fn spawn_target(name: &str) -> PathBuf {
    let name: String =
        name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect();
    std::env::temp_dir().join(format!("saltus-{name}-{}.rrd", std::process::id()))
}

/// A recording that could not be written: an [`crate::Io`] error when a file could not be
/// written, an [`crate::Internal`] one when saltus could not encode or read back its own
/// recording.
fn failed(kind: &str, path: &Path, e: RecordError) -> anyhow::Error {
    match e {
        RecordError::Io { path: file, source } => crate::Io {
            what: format!("the {kind} recording {} ({})", path.display(), file.display()),
            source,
        }
        .into(),
        other => crate::Internal(format!(
            "cannot write the {kind} recording {}: {other}",
            path.display()
        ))
        .into(),
    }
}

/// Writes the recordings asked for, then opens the viewer on the .rrd when `viewer` is set.
pub fn write(
    mission: &RecordedMission<'_>,
    rrd: Option<&Path>,
    mcap: Option<&Path>,
    viewer: Option<&Path>,
) -> anyhow::Result<()> {
    if rrd.is_none() && mcap.is_none() {
        return Ok(());
    }
    let recording = Recording::new(mission, &RecordOptions::default())
        .map_err(|e| crate::Internal(e.to_string()))?;
    // The two files side by side: each encodes the whole scene on its own.
    let (written_rrd, written_mcap) = rayon::join(
        || {
            rrd.map_or(Ok(()), |path| {
                recording.write_rrd(path).map_err(|e| failed("rerun", path, e))
            })
        },
        || {
            let Some(path) = mcap else { return Ok(()) };
            recording.write_mcap(path).map_err(|e| failed("MCAP", path, e))?;
            let layout = saltus_record::foxglove_layout_path(path);
            recording
                .write_foxglove_layout(&layout)
                .map_err(|e| failed("Foxglove layout", &layout, e))
        },
    );
    written_rrd?;
    written_mcap?;
    if let (Some(exe), Some(path)) = (viewer, rrd) {
        std::process::Command::new(exe)
            .arg(path)
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .with_context(|| format!("cannot start {}", exe.display()))?;
        eprintln!("saltus: opened {} in {}", path.display(), exe.display());
    }
    Ok(())
}
