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

/// Where recordings go: each file, when asked for, and the viewer to open on the .rrd.
pub struct Recordings {
    /// The rerun recording.
    pub rrd: Option<PathBuf>,
    /// The MCAP recording (its Foxglove layout beside it).
    pub mcap: Option<PathBuf>,
    /// The viewer to open on the .rrd once written.
    pub viewer: Option<PathBuf>,
}

impl Recordings {
    /// Writes `mission`'s recordings asked for, then opens the viewer on the .rrd.
    pub fn write(&self, mission: &RecordedMission<'_>) -> anyhow::Result<()> {
        let (rrd, mcap, viewer) =
            (self.rrd.as_deref(), self.mcap.as_deref(), self.viewer.as_deref());
        if rrd.is_none() && mcap.is_none() {
            return Ok(());
        }
        Recording::new(mission, &RecordOptions::default())
            .map_err(|e| crate::Internal(e.to_string()))?
            .write_files(rrd, mcap)
            .map_err(|f| failed(f.kind, &f.path, *f.error))?;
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
}

/// The replay `done` as the recordings draw it.
pub fn recorded_replay(done: &saltus_mission::replay::Replay) -> saltus_record::Replay<'_> {
    saltus_record::Replay {
        config: &done.config,
        open_loop: &done.open_loop,
        closed_loops: done
            .closed_loops
            .iter()
            .map(|l| saltus_record::ClosedLoopReplay {
                planner: l.planner.name(),
                closed: &l.closed,
                predicted_success: Some(l.prediction.success),
                reliability: &l.reliability,
            })
            .collect(),
    }
}
