//! The commands a batch prints: how to resume a run.

use std::fmt::Write as _;
use std::path::Path;

/// `text` quoted for a POSIX shell where it needs to be.
#[must_use]
pub fn shell_word(text: &str) -> String {
    let plain = !text.is_empty()
        && text.chars().all(|c| c.is_ascii_alphanumeric() || "_./-=:,+@%".contains(c));
    if plain { text.to_owned() } else { format!("'{}'", text.replace('\'', r"'\''")) }
}

/// The command that resumes a batch run (relative paths as given, from the same folder).
#[must_use]
pub fn resume_command(
    manifest: &Path,
    out: &Path,
    shard: Option<(usize, usize)>,
    montecarlo: Option<usize>,
) -> String {
    let mut c = format!(
        "saltus batch {} --out {}",
        shell_word(&manifest.to_string_lossy()),
        shell_word(&out.to_string_lossy())
    );
    if let Some((i, n)) = shard {
        let _ = write!(c, " --shard {i}/{n}");
    }
    if let Some(runs) = montecarlo {
        let _ = write!(c, " --montecarlo {runs}");
    }
    c.push_str(" --resume");
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_resume_command_quotes_only_what_a_shell_would_split() {
        let c = resume_command(
            "it's here/m.toml".as_ref(),
            "out/r.jsonl".as_ref(),
            Some((2, 5)),
            Some(10),
        );
        assert_eq!(
            c,
            r"saltus batch 'it'\''s here/m.toml' --out out/r.jsonl --shard 2/5 --montecarlo 10 --resume"
        );
        assert_eq!(shell_word(""), "''");
    }
}
