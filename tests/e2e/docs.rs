//! The documents' examples, run or checked against what they show: the README and every page
//! under docs/.
//!
//! - ```` ```console ```` blocks are run: each `$ saltus ...` line, in order, in one scratch
//!   directory per block that sees the repository's `configs/`, `assets/` and `tools/`; it must
//!   exit 0, or the code its `# exit N` comment gives.
//! - ```` ```toml file=PATH ```` blocks are the file at PATH, word for word; ```` ```rust
//!   from=PATH ```` blocks are consecutive lines of it.
//! - Every `saltus SUBCOMMAND` written in a ```` ```text ```` synopsis or a ```` ```sh ````
//!   block names a subcommand whose `--help` lists each `--option` written after it.
//! - Every relative link resolves to a file, and an `#anchor` to a heading of it.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::util::{Dir, Run};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// A fenced block of a Markdown file.
struct Block {
    /// The info string after the opening fence (`console`, `toml file=configs/example.toml`).
    info: String,
    body: String,
    /// The file and the line of the opening fence, for messages.
    at: String,
}

/// README.md, the other top-level documents, and every page under docs/.
fn documents() -> Vec<PathBuf> {
    let root = Path::new(ROOT);
    let mut files: Vec<PathBuf> = ["README.md", "ARCHITECTURE.md", "BENCHMARKS.md", "CHANGELOG.md"]
        .iter()
        .map(|name| root.join(name))
        .collect();
    let mut dirs = vec![root.join("docs")];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "md") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn relative(path: &Path) -> String {
    path.strip_prefix(ROOT).unwrap_or(path).display().to_string()
}

/// The fenced blocks of a document, and its text outside them.
fn split(path: &Path) -> (Vec<Block>, String) {
    let (mut blocks, mut prose) = (Vec::new(), String::new());
    let mut open: Option<Block> = None;
    for (i, line) in read(path).lines().enumerate() {
        let fence = line.trim_start().strip_prefix("```");
        match (&mut open, fence) {
            (None, Some(info)) => {
                let at = format!("{}:{}", relative(path), i + 1);
                open = Some(Block { info: info.trim().to_owned(), body: String::new(), at });
            }
            (Some(_), Some(_)) => blocks.extend(open.take()),
            (Some(block), None) => {
                block.body.push_str(line);
                block.body.push('\n');
            }
            (None, None) => {
                prose.push_str(line);
                prose.push('\n');
            }
        }
    }
    assert!(open.is_none(), "{}: a code block is not closed", relative(path));
    (blocks, prose)
}

impl Block {
    /// The file its info string names after `key` (`file=`, `from=`), read, with its path.
    fn named_file(&self, key: &str) -> Option<(&str, String)> {
        let path = self.info.split_whitespace().find_map(|w| w.strip_prefix(key))?;
        Some((path, read(&Path::new(ROOT).join(path))))
    }
}

fn all_blocks() -> Vec<Block> {
    documents().iter().flat_map(|path| split(path).0).collect()
}

/// A scratch directory in which `configs/`, `assets/` and `tools/` are the repository's.
fn scratch() -> Dir {
    let dir = Dir::new();
    for name in ["configs", "assets", "tools"] {
        std::os::unix::fs::symlink(Path::new(ROOT).join(name), dir.file(name)).unwrap();
    }
    dir
}

/// `$ saltus ARGS  # exit N` into the arguments and the exit code expected.
fn console_command(line: &str) -> Option<(Vec<&str>, i32)> {
    let command = line.strip_prefix("$ saltus ")?;
    let (command, comment) = command.split_once('#').unwrap_or((command, ""));
    let code = comment
        .trim()
        .strip_prefix("exit ")
        .map_or(0, |n| n.split(|c: char| !c.is_ascii_digit()).next().unwrap().parse().unwrap());
    Some((command.split_whitespace().collect(), code))
}

#[test]
fn console_examples_run_as_written() {
    let mut commands = 0;
    for block in all_blocks().iter().filter(|b| b.info == "console") {
        let dir = scratch();
        for line in block.body.lines() {
            let Some((args, code)) = console_command(line) else {
                assert!(!line.starts_with('$'), "{}: only `$ saltus` is run: {line}", block.at);
                continue;
            };
            let Run { code: got, stderr, .. } = dir.run(&args);
            assert_eq!(got, code, "{}: `{line}` exited {got}:\n{stderr}", block.at);
            commands += 1;
        }
    }
    assert!(commands >= 10, "only {commands} console examples found");
}

/// Whether `part`'s lines are consecutive lines of `whole`, indentation aside.
fn is_excerpt(part: &str, whole: &str) -> bool {
    let part: Vec<&str> = part.lines().map(str::trim_start).collect();
    let whole: Vec<&str> = whole.lines().map(str::trim_start).collect();
    !part.is_empty() && whole.windows(part.len()).any(|w| w == part.as_slice())
}

#[test]
fn excerpt_blocks_are_part_of_the_files_they_name() {
    let mut excerpts = 0;
    for block in all_blocks() {
        let Some((path, file)) = block.named_file("from=") else { continue };
        assert!(is_excerpt(&block.body, &file), "{}: the block is not in {path}", block.at);
        excerpts += 1;
    }
    assert!(excerpts >= 1, "no block names the file it is taken from");
    assert!(!is_excerpt("let a = 1;\nlet b = 2;\n", "let a = 1;\nlet c = 3;\nlet b = 2;\n"));
}

#[test]
fn file_blocks_are_the_files_they_name() {
    let mut files = 0;
    for block in all_blocks() {
        let Some((path, file)) = block.named_file("file=") else { continue };
        assert_eq!(block.body, file, "{}: the block and {path} differ", block.at);
        files += 1;
    }
    assert!(files >= 1, "no block names its file");
}

/// The `--options` that `saltus SUBCOMMAND --help` lists.
fn options_of(subcommand: &str) -> BTreeSet<String> {
    let help = Dir::new().run(&[subcommand, "--help"]);
    assert_eq!(help.code, 0, "`saltus {subcommand} --help`: {}", help.stderr);
    options(&help.stdout)
}

fn options(text: &str) -> BTreeSet<String> {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
        .filter(|w| w.len() > 2 && w.starts_with("--") && !w.starts_with("---"))
        .map(str::to_owned)
        .collect()
}

/// Each `saltus SUBCOMMAND` of a synopsis or shell block, with the text written after it up to
/// the next one (a synopsis's continuation lines belong to the command above them).
fn commands_in(block: &Block) -> Vec<(String, String)> {
    let mut found: Vec<(String, String)> = Vec::new();
    for line in block.body.lines() {
        let line = line.split(" #").next().unwrap();
        if line.trim_start().starts_with('#') {
            continue;
        }
        let start = ["saltus ", "cargo run --release --locked -- "]
            .iter()
            .filter_map(|p| line.find(p).map(|i| i + p.len()))
            .next();
        match (start, found.last_mut()) {
            (Some(i), _) => {
                let rest = &line[i..];
                let (sub, args) = rest.split_once(' ').unwrap_or((rest, ""));
                found.push((sub.to_owned(), args.to_owned()));
            }
            (None, Some(last)) if block.info == "text" => last.1.push_str(line),
            _ => {}
        }
    }
    found
}

#[test]
fn every_option_written_is_one_the_command_has() {
    let subcommands = ["chta", "slice", "plan", "run", "batch", "merge"];
    let mut checked = 0;
    for block in all_blocks().iter().filter(|b| b.info == "text" || b.info == "sh") {
        for (sub, args) in commands_in(block) {
            if !subcommands.contains(&sub.as_str()) {
                continue;
            }
            let known = options_of(&sub);
            for option in options(&args) {
                assert!(known.contains(&option), "{}: `saltus {sub}` has no {option}", block.at);
                checked += 1;
            }
        }
    }
    assert!(checked >= 20, "only {checked} options checked");
}

/// GitHub's anchor of a heading: lower case, spaces to hyphens, other punctuation dropped.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

fn anchors(path: &Path) -> BTreeSet<String> {
    let (_, prose) = split(path);
    let mut seen = BTreeSet::new();
    let headings = prose.lines().filter(|l| l.starts_with('#'));
    for heading in headings.filter_map(|l| l.trim_start_matches('#').strip_prefix(' ')) {
        let base = anchor(heading);
        let name = (0..).map(|n| if n == 0 { base.clone() } else { format!("{base}-{n}") });
        let free = name.into_iter().find(|a| !seen.contains(a)).unwrap();
        seen.insert(free);
    }
    seen
}

/// The targets of the Markdown links `[text](target)` of a document's prose.
fn links(prose: &str) -> Vec<String> {
    let mut found = Vec::new();
    for line in prose.lines() {
        let mut rest = line;
        while let Some(i) = rest.find("](") {
            let tail = &rest[i + 2..];
            let end = tail.find(')').unwrap_or(tail.len());
            found.push(tail[..end].to_owned());
            rest = &tail[end..];
        }
    }
    found
}

#[test]
fn relative_links_resolve_to_files_and_headings() {
    let mut checked = 0;
    for path in documents() {
        let (_, prose) = split(&path);
        for target in links(&prose) {
            if target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            let (file, fragment) = target.split_once('#').unwrap_or((&target, ""));
            let to = if file.is_empty() { path.clone() } else { path.parent().unwrap().join(file) };
            assert!(to.exists(), "{}: the link {target} leads nowhere", relative(&path));
            if !fragment.is_empty() {
                assert!(
                    anchors(&to).contains(fragment),
                    "{}: {} has no heading #{fragment}",
                    relative(&path),
                    relative(&to)
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 30, "only {checked} links checked");
}

#[test]
fn the_anchor_of_a_heading_is_githubs() {
    assert_eq!(anchor("Routes across the terrain"), "routes-across-the-terrain");
    assert_eq!(anchor("Replaying a plan: `saltus run`"), "replaying-a-plan-saltus-run");
    assert_eq!(anchor("DEMs larger than memory"), "dems-larger-than-memory");
}
