//! The results file: one JSON line per mission, each written whole and flushed as the mission
//! finishes. A run killed at any moment leaves at most one torn last line, which a resumed run
//! cuts off before it skips every id already there.

use std::collections::BTreeSet;
use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};

use crate::line::Line;
use crate::tally::Tally;
use crate::{BatchError, InternalError};

/// The complete lines of a results file: (line number, text), where they end in bytes, and
/// whether a torn last line follows them (a run killed mid-write).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Complete {
    /// (line number from 1, text without its newline), empty lines left out.
    pub lines: Vec<(usize, String)>,
    /// The length in bytes of the file's complete lines.
    pub end: u64,
    /// Whether bytes follow the last newline.
    pub torn: bool,
}

/// The complete lines of the results file at `path`.
///
/// # Errors
/// [`BatchError::Read`], [`BatchError::NotUtf8`].
pub fn read_complete(path: &Path) -> Result<Complete, BatchError> {
    let bytes =
        std::fs::read(path).map_err(|source| BatchError::Read { path: path.to_owned(), source })?;
    // Bytes, not a string: a torn line may end inside a multi-byte character.
    let end = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let text = std::str::from_utf8(&bytes[..end])
        .map_err(|source| BatchError::NotUtf8 { path: path.to_owned(), source })?;
    let lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.is_empty())
        .map(|(n, l)| (n + 1, l.to_owned()))
        .collect();
    Ok(Complete { lines, end: end as u64, torn: end < bytes.len() })
}

/// Parses one complete line of `path`, as [`read_complete`] gives it.
///
/// # Errors
/// [`BatchError::NotALine`].
pub fn parse_line(path: &Path, (n, text): &(usize, String)) -> Result<Line, BatchError> {
    saltus_format::from_json_at(text).map_err(|(field, source)| BatchError::NotALine {
        path: path.to_owned(),
        line: *n,
        field,
        source,
    })
}

/// What an output holds already, for a run that adds to it: its ids, their part of the
/// summary, and where its complete lines end.
#[derive(Debug, Default)]
pub struct Done {
    /// The ids of its lines.
    pub ids: BTreeSet<String>,
    /// Its lines' tally.
    pub tally: Tally,
    /// The length in bytes of its complete lines: what [`Output::open`] keeps.
    pub end: u64,
}

/// What the output `out` holds already: with `resume`, its complete lines (nothing when there
/// is no file); without, nothing, and it must be empty or absent.
///
/// # Errors
/// [`BatchError::OutputExists`] without `resume` on an output with lines; with it,
/// [`read_complete`]'s and [`parse_line`]'s.
pub fn done(out: &Path, resume: bool) -> Result<Done, BatchError> {
    let mut done = Done::default();
    if resume && out.exists() {
        let c = read_complete(out)?;
        for l in &c.lines {
            let line = parse_line(out, l)?;
            done.tally.add(&line);
            done.ids.insert(line.id);
        }
        done.end = c.end;
    } else if !resume && std::fs::metadata(out).is_ok_and(|md| md.len() > 0) {
        return Err(BatchError::OutputExists { path: out.to_owned() });
    }
    Ok(done)
}

/// A results file open for appending, shared by the threads of a run: one line at a time.
#[derive(Debug)]
pub struct Output {
    path: PathBuf,
    file: Mutex<File>,
}

impl Output {
    /// Opens (or creates) `out` for appending, cut back to the complete lines of `done` (a
    /// torn last line left by a killed run goes).
    ///
    /// # Errors
    /// [`BatchError::Io`].
    pub fn open(out: &Path, done: &Done) -> Result<Self, BatchError> {
        let io = |source| BatchError::Io { what: out.display().to_string(), source };
        let file = std::fs::OpenOptions::new().create(true).append(true).open(out).map_err(io)?;
        file.set_len(done.end).map_err(io)?;
        Ok(Self { path: out.to_owned(), file: Mutex::new(file) })
    }

    /// Appends `line`, whole or not at all: a write that fails part-way (a full disk, a file
    /// size limit) is cut back, so the file ends with the last whole line.
    ///
    /// # Errors
    /// [`BatchError::Io`], [`BatchError::Internal`] when the line cannot be encoded or a writer
    /// thread failed.
    pub fn write(&self, line: &Line) -> Result<(), BatchError> {
        let mut text = serde_json::to_string(line)
            .map_err(|e| BatchError::Internal(InternalError::Encode(e)))?;
        text.push('\n');
        let mut f =
            self.file.lock().map_err(|_| BatchError::Internal(InternalError::WriterThread))?;
        write_whole(&mut f, text.as_bytes())
            .map_err(|source| BatchError::Io { what: self.path.display().to_string(), source })
    }

    /// Waits for the line being written, and holds off every other while the guard lives: what
    /// a run stopped by a signal takes before it exits, so that every line is whole.
    pub fn hold(&self) -> MutexGuard<'_, File> {
        self.file.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

fn write_whole(f: &mut File, text: &[u8]) -> std::io::Result<()> {
    let before = f.metadata()?.len();
    let result = f.write_all(text).and_then(|()| f.flush());
    if result.is_err() {
        let _ = f.set_len(before);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(id: &str) -> Line {
        Line {
            status: crate::Status::Feasible,
            hop_count: Some(2),
            total_takeoff_speed: Some(9.5),
            points_per_segment: Some(3),
            time_s: 0.25,
            ..Line::fresh(id, [30.0, 40.0, 0.0])
        }
    }

    #[test]
    fn resuming_cuts_a_torn_last_line_and_keeps_every_whole_one() {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let out = dir.path().join("r.jsonl");
        let a = serde_json::to_string(&line("a")).expect("json");
        let b = serde_json::to_string(&line("b")).expect("json");
        // The torn line ends inside a multi-byte character.
        let torn = "{\"id\":\"c\",\"terrain\":\"\u{e9}";
        let torn = &torn.as_bytes()[..torn.len() - 1];
        let mut bytes = format!("{a}\n\n{b}\n").into_bytes();
        bytes.extend_from_slice(torn);
        std::fs::write(&out, &bytes).expect("written");

        let c = read_complete(&out).expect("readable");
        assert!(c.torn);
        assert_eq!(c.lines.iter().map(|l| l.0).collect::<Vec<_>>(), [1, 3]);
        let before = done(&out, true).expect("resumable");
        assert_eq!(before.ids.iter().map(String::as_str).collect::<Vec<_>>(), ["a", "b"]);
        assert_eq!(before.end as usize, a.len() + b.len() + 3);
        assert!(summary_of(&before).starts_with("2 missions: 2 feasible"));

        let output = Output::open(&out, &before).expect("opened");
        output.write(&line("c")).expect("appended");
        let text = std::fs::read_to_string(&out).expect("UTF-8 again");
        let ids: Vec<String> = read_complete(&out)
            .expect("readable")
            .lines
            .iter()
            .map(|l| parse_line(&out, l).expect("a line").id)
            .collect();
        assert_eq!(ids, ["a", "b", "c"], "{text}");
        assert!(!read_complete(&out).expect("readable").torn);
    }

    fn summary_of(d: &Done) -> String {
        crate::summary(&d.tally)
    }

    #[test]
    fn a_run_that_does_not_resume_refuses_an_output_with_lines() {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let out = dir.path().join("r.jsonl");
        assert_eq!(done(&out, false).expect("absent is fine").end, 0);
        std::fs::write(&out, "").expect("written");
        assert!(done(&out, false).is_ok(), "an empty output is fine");
        std::fs::write(&out, "x\n").expect("written");
        assert!(matches!(done(&out, false), Err(BatchError::OutputExists { .. })));
        assert!(matches!(done(&out, true), Err(BatchError::NotALine { line: 1, .. })));
        std::fs::write(&out, b"\xff\n").expect("written");
        assert!(matches!(done(&out, true), Err(BatchError::NotUtf8 { .. })));
    }

    #[test]
    fn a_line_with_an_unknown_status_or_routing_is_an_error_naming_the_field() {
        let out = Path::new("r.jsonl");
        let good = serde_json::to_string(&line("a")).expect("json");
        for (field, from, to) in [
            ("status", r#""status":"feasible""#, r#""status":"maybe""#),
            ("routing", r#""status":"feasible""#, r#""status":"feasible","routing":"zigzag""#),
        ] {
            let bad = good.replace(from, to);
            assert_ne!(bad, good, "{from} in {good}");
            let e = parse_line(out, &(3, bad)).expect_err("an unknown value");
            assert!(matches!(&e, BatchError::NotALine { line: 3, field: f, .. } if f == field));
            assert!(e.to_string().ends_with(&format!("line 3 is not a result line (at {field})")));
        }
        assert!(parse_line(out, &(1, good)).is_ok());
    }
}
