//! Faults (issue 15): two batches on one output, SIGINT and SIGTERM mid-run, a file size limit
//! on the output, hostile sizes under a memory limit.

use std::collections::BTreeSet;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::batch::manifest;
use crate::util::Dir;

/// A slow batch (each mission replayed 20 times, one thread, about 50 ms a mission) in the
/// background.
fn spawn_slow(dir: &Dir, out: &str) -> Child {
    Command::new(env!("CARGO_BIN_EXE_saltus"))
        .args(["batch", "m.toml", "--out", out, "--jobs", "1", "--montecarlo", "20"])
        .current_dir(dir.file(""))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits until `ready` holds (at most 60 s).
fn wait_for(what: &str, ready: impl Fn() -> bool) {
    let t0 = Instant::now();
    while !ready() {
        assert!(t0.elapsed() < Duration::from_secs(60), "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The ids of the output's lines, each line checked whole JSON and the file checked to end
/// with a newline.
fn ids(dir: &Dir, out: &str) -> Vec<String> {
    let text = std::fs::read_to_string(dir.file(out)).unwrap();
    assert!(text.is_empty() || text.ends_with('\n'), "a torn last line in {out}");
    text.lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            v["id"].as_str().unwrap().to_owned()
        })
        .collect()
}

/// Asserts every one of `count` missions is in `out` exactly once.
fn each_once(dir: &Dir, out: &str, count: usize) {
    let got = ids(dir, out);
    let unique: BTreeSet<&String> = got.iter().collect();
    assert_eq!((got.len(), unique.len()), (count, count), "every mission exactly once");
}

fn stderr_of(child: Child) -> (i32, String) {
    let out = child.wait_with_output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn a_second_batch_on_the_same_output_stops_naming_the_first() {
    let dir = Dir::new();
    // 58 generated and 2 explicit missions.
    manifest(&dir, 58);
    let mut first = spawn_slow(&dir, "r.jsonl");
    let pid = first.id();
    let lock = dir.file("r.jsonl.lock");
    wait_for("the first run's lock", || {
        std::fs::read_to_string(&lock).is_ok_and(|t| t.trim() == pid.to_string())
    });
    for args in [
        &["batch", "m.toml", "--out", "r.jsonl", "--resume"][..],
        &["batch", "m.toml", "--out", "r.jsonl"],
    ] {
        let second = dir.run(args);
        assert_eq!(second.code, 2, "{}", second.stderr);
        let want = format!("r.jsonl is being written by another saltus batch or merge (pid {pid}");
        assert!(second.stderr.contains(&want), "{want:?} in:\n{}", second.stderr);
        assert!(second.stderr.contains("--resume"), "{}", second.stderr);
    }
    // A merge into the output a batch is writing would replace its lines.
    dir.write("s.jsonl", "");
    let merge = dir.run(&["merge", "r.jsonl", "s.jsonl"]);
    assert_eq!(merge.code, 2, "{}", merge.stderr);
    let want = format!("(pid {pid}, which holds the lock");
    assert!(merge.stderr.contains(&want), "{want:?} in:\n{}", merge.stderr);
    assert!(merge.stderr.contains("then merge"), "{}", merge.stderr);
    assert!(first.try_wait().unwrap().is_none(), "the first run was left alone");
    // SIGKILL leaves the lock file behind but not the lock: --resume goes on.
    first.kill().unwrap();
    first.wait().unwrap();
    assert!(lock.exists());
    let done = ids(&dir, "r.jsonl").len();
    assert!(done < 60, "killed mid-run ({done} lines)");
    let resumed = dir.run(&["batch", "m.toml", "--out", "r.jsonl", "--resume"]);
    assert_eq!(resumed.code, 0, "{}", resumed.stderr);
    each_once(&dir, "r.jsonl", 60);
    assert!(!lock.exists(), "a finished run removes its lock file");
}

#[test]
fn sigint_and_sigterm_stop_between_lines_and_resume_finishes() {
    let dir = Dir::new();
    // 58 generated and 2 explicit missions.
    manifest(&dir, 58);
    for (sig, name, code) in [("INT", "SIGINT", 130), ("TERM", "SIGTERM", 143)] {
        let out = format!("{name}.jsonl");
        let child = spawn_slow(&dir, &out);
        wait_for("three lines", || {
            std::fs::read_to_string(dir.file(&out)).is_ok_and(|t| t.lines().count() >= 3)
        });
        let sent = Command::new("kill").args(["-s", sig, &child.id().to_string()]).status();
        assert!(sent.unwrap().success());
        let (got, stderr) = stderr_of(child);
        assert_eq!(got, code, "{stderr}");
        assert!(stderr.contains(&format!("interrupted by {name}")), "{stderr}");
        let resume = format!("saltus batch m.toml --out {out} --montecarlo 20 --resume");
        assert!(stderr.contains(&resume), "{resume:?} in:\n{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        let done = ids(&dir, &out);
        assert!((3..60).contains(&done.len()), "{} lines after {name}", done.len());
        assert!(!dir.file(&format!("{out}.lock")).exists());
        let resumed =
            dir.run(&["batch", "m.toml", "--out", &out, "--montecarlo", "20", "--resume"]);
        assert_eq!(resumed.code, 0, "{}", resumed.stderr);
        assert!(
            resumed.stderr.contains(&format!("{} already in", done.len())),
            "{}",
            resumed.stderr
        );
        each_once(&dir, &out, 60);
    }
}

/// Runs `saltus ARGS` in `dir` through `sh` with the shell commands `limits` first.
fn run_limited(dir: &Dir, limits: &str, args: &[&str]) -> crate::util::Run {
    let mut script = format!("{limits}; exec \"$0\"");
    for i in 1..=args.len() {
        script.push_str(&format!(" \"${{{i}}}\""));
    }
    let out = Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_saltus"))
        .args(args)
        .current_dir(dir.file(""))
        .output()
        .unwrap();
    crate::util::Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

#[test]
fn a_full_output_stops_at_once_and_resume_completes_it() {
    let dir = Dir::new();
    manifest(&dir, 198);
    // 16 blocks of 512 bytes: about 30 of the 200 lines fit. SIGXFSZ ignored, so the write
    // that crosses the limit fails with EFBIG instead of killing the process.
    let full = run_limited(
        &dir,
        "trap '' XFSZ; ulimit -f 16",
        &["batch", "m.toml", "--out", "r.jsonl", "--jobs", "2"],
    );
    assert_eq!(full.code, 4, "{}", full.stderr);
    assert!(full.stderr.contains("cannot write r.jsonl"), "{}", full.stderr);
    assert!(full.stderr.contains("File too large"), "{}", full.stderr);
    assert!(!full.stderr.contains("panicked"), "{}", full.stderr);
    let size = std::fs::metadata(dir.file("r.jsonl")).unwrap().len();
    assert!(size <= 16 * 512, "{size} bytes");
    let done = ids(&dir, "r.jsonl");
    assert!((10..200).contains(&done.len()), "{} lines before the limit", done.len());
    let resumed = dir.run(&["batch", "m.toml", "--out", "r.jsonl", "--resume"]);
    assert_eq!(resumed.code, 0, "{}", resumed.stderr);
    assert!(resumed.stderr.contains(&format!("{} already in", done.len())), "{}", resumed.stderr);
    each_once(&dir, "r.jsonl", 200);
}

/// A chain file on a 76 m flat segment, with `extra` keys.
fn chain(extra: &str) -> String {
    format!(
        r#"{{"gravity": 3.711, "clearance": 0.05, "vertices": [[0.0, 0.0], [76.0, 0.0]],
  "segments": [{{"forward": {{"takeoff_deg": [60, 90], "max_takeoff_speed": 10,
                "landing_deg": [-90, -60], "max_landing_speed": 10}}}}],
  "start": [0.0, 0.0], "goal": [76.0, 0.0]{extra}}}"#
    )
}

#[test]
fn hostile_sizes_are_errors_under_a_memory_limit() {
    let dir = Dir::new();
    let root = env!("CARGO_MANIFEST_DIR");
    let demo = std::fs::read_to_string(format!("{root}/configs/demo.toml"))
        .unwrap()
        .replace("../assets/terrain/demo.asc", &format!("{root}/assets/terrain/demo.asc"));
    let with = |key: &str, value: &str| {
        let mut out: Vec<String> = demo
            .lines()
            .map(|l| {
                if l.starts_with(&format!("{key} =")) {
                    format!("{key} = {value}")
                } else {
                    l.to_owned()
                }
            })
            .collect();
        out.push(String::new());
        out.join("\n")
    };
    dir.write("far.toml", &with("goal", "[1.0e9, 30.5, 3.43]"));
    dir.write("far-start.toml", &with("start", "[-1.0e9, 30.5, 0.09]"));
    dir.write("k.toml", &with("points_per_segment", "1000000000000"));
    dir.write("huge.toml", &with("terrain", "\"huge.asc\""));
    dir.write(
        "huge.asc",
        "ncols 1000000\nnrows 1000000\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n1 2 3\n",
    );
    dir.write("k.json", &chain(r#", "points_per_segment": 1000000000000"#));
    // A chain file of 100 MB (sparse: the size is what is refused).
    let big = std::fs::File::create(dir.file("big.json")).unwrap();
    big.set_len(100 << 20).unwrap();
    manifest(&dir, 1_000_000_000_000);
    dir.write("demo.toml", &demo);
    // 1 GiB of address space: the demo plans in it, no claim below fits in it.
    let limit = "ulimit -v 1048576";
    let fits = run_limited(&dir, limit, &["plan", "demo.toml"]);
    assert_eq!(fits.code, 0, "{}", fits.stderr);
    let cases: [(&[&str], &[&str]); 7] = [
        (&["plan", "far.toml"], &["the goal (1000000000, 30.5) is outside the terrain"]),
        (&["plan", "far-start.toml"], &["the start (-1000000000, 30.5) is outside the terrain"]),
        (&["plan", "k.toml"], &["1000000000000 points per segment make", "more than the limit"]),
        (&["plan", "huge.toml"], &["huge.asc", "ncols x nrows is 1000000 x 1000000", "at most"]),
        (&["chta", "k.json"], &["k.json", "1000000000000 points per segment make"]),
        (&["chta", "big.json"], &["big.json", "104857600 bytes; at most 67108864 are read"]),
        (
            &["batch", "m.toml", "--out", "r.jsonl"],
            &["m.toml", "generate[0].count: 1000000000000 makes", "at most 10000000"],
        ),
    ];
    for (args, says) in cases {
        let run = run_limited(&dir, limit, args);
        assert_eq!(run.code, 2, "{args:?}: {}", run.stderr);
        for s in says {
            assert!(run.stderr.contains(s), "{args:?}: {s:?} in:\n{}", run.stderr);
        }
        assert!(!run.stderr.contains("memory allocation"), "{args:?}: {}", run.stderr);
    }
    assert!(!dir.file("r.jsonl").exists(), "nothing written for a refused manifest");
}

#[test]
fn fuzz_regressions_stay_fixed() {
    // tools/fuzz replays every input kept in tests/fuzz/regressions/TARGET/ through the command
    // that reads it: no panic, no signal, no hang, only exit codes main.rs defines.
    let root = env!("CARGO_MANIFEST_DIR");
    let out = Command::new("python3")
        .args([&format!("{root}/tools/fuzz"), "replay", "--bin", env!("CARGO_BIN_EXE_saltus")])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("mtl/kd-two-numbers.mtl: exit 2"), "{text}");
    assert!(text.contains(", 0 findings"), "{text}");
}
