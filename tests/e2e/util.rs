//! Runs the real CLI in a temporary directory.

use std::path::PathBuf;
use std::process::{Command, Output};

/// A temporary working directory for one test.
pub struct Dir {
    tmp: tempfile::TempDir,
}

/// What one run of the CLI did.
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

impl Run {
    /// The stdout parsed as JSON.
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.stdout)
            .unwrap_or_else(|e| panic!("stdout is not JSON ({e}):\n{}", self.stdout))
    }
}

/// Asserts that the run's standard error says every one of `texts`.
pub fn says(run: &Run, texts: &[&str]) {
    for t in texts {
        assert!(run.stderr.contains(t), "expected {t:?} in:\n{}", run.stderr);
    }
}

impl Dir {
    pub fn new() -> Self {
        Self { tmp: tempfile::tempdir().expect("temporary directory") }
    }

    /// The path of `name` inside the directory.
    pub fn file(&self, name: &str) -> PathBuf {
        self.tmp.path().join(name)
    }

    /// Writes `contents` to `name` inside the directory and returns its path.
    pub fn write(&self, name: &str, contents: &str) -> PathBuf {
        let p = self.tmp.path().join(name);
        std::fs::write(&p, contents).expect("write test file");
        p
    }

    /// Rewrites `name` inside the directory as `change` makes its text.
    pub fn edit(&self, name: &str, change: impl FnOnce(&str) -> String) {
        let text = std::fs::read_to_string(self.file(name)).expect("read test file");
        self.write(name, &change(&text));
    }

    /// Runs `saltus ARGS...` in the directory.
    pub fn run(&self, args: &[&str]) -> Run {
        self.run_with_env(args, &[])
    }

    /// Runs `saltus ARGS...` in the directory with extra environment variables.
    pub fn run_with_env(&self, args: &[&str], env: &[(&str, &str)]) -> Run {
        let Output { status, stdout, stderr } = Command::new(env!("CARGO_BIN_EXE_saltus"))
            .args(args)
            .envs(env.iter().copied())
            .current_dir(self.tmp.path())
            .output()
            .expect("run saltus");
        let run = Run {
            code: status.code().unwrap_or(-1),
            stdout: String::from_utf8_lossy(&stdout).into_owned(),
            stderr: String::from_utf8_lossy(&stderr).into_owned(),
        };
        assert!(!run.stderr.contains("panicked"), "saltus panicked:\n{}", run.stderr);
        run
    }
}
