//! `saltus batch` and `saltus merge`: lines per mission, bad missions as lines, resuming after a
//! kill, sharding (by flag and by job-array environment) and merging back.

use std::collections::BTreeSet;

use crate::util::{Dir, Run, says};

/// A manifest of `count` generated missions and two explicit ones on the demo terrain.
pub(crate) fn manifest(dir: &Dir, count: usize) {
    let root = env!("CARGO_MANIFEST_DIR");
    dir.write(
        "m.toml",
        &format!(
            r#"scenario = "{root}/configs/demo.toml"
[[terrain]]
id = "demo"
path = "{root}/assets/terrain/demo.asc"
[[mission]]
id = "m-001"
terrain = "demo"
start = [5.5, 30.5, 0.09]
goal = [115.5, 30.5, 3.43]
[[mission]]
id = "m-off"
terrain = "demo"
start = [5.5, 30.5, 0.09]
goal = [215.5, 30.5, 3.43]
[[generate]]
terrain = "demo"
count = {count}
seed = 7
min_distance = 20.0
max_distance = 60.0
"#
        ),
    );
}

fn lines(dir: &Dir, name: &str) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.file(name))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// `saltus batch m.toml --out <out>` with `options`, which must succeed.
fn batch_run(dir: &Dir, out: &str, options: &[&str]) -> Run {
    let run = dir.run(&[&["batch", "m.toml", "--out", out][..], options].concat());
    assert_eq!(run.code, 0, "{}", run.stderr);
    run
}

/// The lines of [`batch_run`].
fn batch(dir: &Dir, out: &str, options: &[&str]) -> Vec<serde_json::Value> {
    batch_run(dir, out, options);
    lines(dir, out)
}

fn ids(lines: &[serde_json::Value]) -> Vec<String> {
    lines.iter().map(|l| l["id"].as_str().unwrap().to_owned()).collect()
}

/// A sort key of an id in natural order: runs of digits as numbers.
fn natural(id: &str) -> Vec<(String, u64)> {
    let mut key = Vec::new();
    let mut rest = id;
    while !rest.is_empty() {
        let text_end = rest.find(|c: char| c.is_ascii_digit()).unwrap_or(rest.len());
        let (text, tail) = rest.split_at(text_end);
        let num_end = tail.find(|c: char| !c.is_ascii_digit()).unwrap_or(tail.len());
        let (num, tail) = tail.split_at(num_end);
        key.push((text.to_owned(), num.parse().unwrap_or(0)));
        rest = tail;
    }
    key
}

#[test]
fn every_mission_is_one_line_and_bad_ones_say_why() {
    let dir = Dir::new();
    manifest(&dir, 30);
    let run = batch_run(&dir, "r.jsonl", &["--jobs", "2"]);
    let all = lines(&dir, "r.jsonl");
    assert_eq!(all.len(), 32);
    let unique: BTreeSet<String> = ids(&all).into_iter().collect();
    assert_eq!(unique.len(), 32, "each id once");
    assert!(unique.contains("demo-7-0") && unique.contains("demo-7-29"));
    for l in &all {
        for key in [
            "id",
            "terrain",
            "start",
            "goal",
            "status",
            "hop_count",
            "total_takeoff_speed",
            "points_per_segment",
            "time_s",
        ] {
            assert!(l.get(key).is_some(), "{key} in {l}");
        }
        let d = (l["goal"][0].as_f64().unwrap() - l["start"][0].as_f64().unwrap())
            .hypot(l["goal"][1].as_f64().unwrap() - l["start"][1].as_f64().unwrap());
        if l["id"].as_str().unwrap().starts_with("demo-7-") {
            assert!((20.0 - 1e-9..=60.0 + 1e-9).contains(&d), "generated distance {d}");
        }
    }
    let off = all.iter().find(|l| l["id"] == "m-off").unwrap();
    assert_eq!(off["status"], "error");
    assert!(off["reason"].as_str().unwrap().contains("leaves the terrain"), "{off}");
    let m1 = all.iter().find(|l| l["id"] == "m-001").unwrap();
    assert_eq!((m1["status"].as_str(), m1["hop_count"].as_u64()), (Some("feasible"), Some(6)));
    assert!(run.stdout.contains("32 missions") && run.stdout.contains("hops:"), "{}", run.stdout);
    assert!(std::fs::read_to_string(dir.file("r.svg")).unwrap().starts_with("<svg"));
    // Without --resume an existing output is refused rather than mixed into.
    assert_eq!(dir.run(&["batch", "m.toml", "--out", "r.jsonl"]).code, 2);
}

#[test]
fn resume_skips_what_is_done_and_cuts_a_torn_line() {
    let dir = Dir::new();
    manifest(&dir, 20);
    assert_eq!(dir.run(&["batch", "m.toml", "--out", "full.jsonl"]).code, 0);
    let full = std::fs::read_to_string(dir.file("full.jsonl")).unwrap();
    // Keep 7 whole lines and half of the 8th, as a kill mid-write would.
    let cut: usize = full.lines().take(7).map(|l| l.len() + 1).sum::<usize>() + 40;
    std::fs::write(dir.file("part.jsonl"), &full[..cut]).unwrap();
    let got = ids(&batch(&dir, "part.jsonl", &["--resume"]));
    let want: BTreeSet<String> = ids(&lines(&dir, "full.jsonl")).into_iter().collect();
    assert_eq!(got.len(), want.len(), "every mission exactly once");
    assert_eq!(got.into_iter().collect::<BTreeSet<_>>(), want);
}

#[test]
fn a_kill_at_any_moment_then_resume_gives_every_mission_once() {
    let dir = Dir::new();
    manifest(&dir, 400);
    let mut partial = 0;
    // At fixed moments, and (0) as soon as the first line is written, however loaded the
    // machine: that kill lands mid-run unless the whole batch ran within one poll.
    for delay_ms in [0, 60, 150, 300] {
        let out = format!("k{delay_ms}.jsonl");
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_saltus"))
            .args(["batch", "m.toml", "--out", &out, "--jobs", "2"])
            .current_dir(dir.file(""))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        if delay_ms == 0 {
            let started = std::time::Instant::now();
            while !std::fs::read_to_string(dir.file(&out)).unwrap_or_default().contains('\n')
                && started.elapsed() < std::time::Duration::from_secs(30)
            {
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
        } else {
            std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        }
        // SIGKILL: no chance to clean up.
        child.kill().unwrap();
        child.wait().unwrap();
        let before = std::fs::read_to_string(dir.file(&out)).unwrap_or_default();
        if !before.is_empty() && before.lines().count() < 402 {
            partial += 1;
        }
        let got = ids(&batch(&dir, &out, &["--resume"]));
        let unique: BTreeSet<String> = got.iter().cloned().collect();
        assert_eq!((got.len(), unique.len()), (402, 402), "after a kill at {delay_ms} ms");
    }
    assert!(partial > 0, "at least one kill landed mid-run");
}

#[test]
fn shards_merge_into_the_unsharded_run() {
    let dir = Dir::new();
    manifest(&dir, 25);
    assert_eq!(dir.run(&["batch", "m.toml", "--out", "all.jsonl"]).code, 0);
    assert_eq!(dir.run(&["batch", "m.toml", "--out", "s0.jsonl", "--shard", "0/3"]).code, 0);
    assert_eq!(dir.run(&["batch", "m.toml", "--out", "s1.jsonl", "--shard", "1/3"]).code, 0);
    // The third shard from a Slurm job array's environment (1-based task ids).
    let env = [
        ("SLURM_ARRAY_TASK_ID", "3"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
    ];
    assert_eq!(dir.run_with_env(&["batch", "m.toml", "--out", "s2.jsonl"], &env).code, 0);
    let sizes: Vec<usize> =
        ["s0.jsonl", "s1.jsonl", "s2.jsonl"].iter().map(|f| lines(&dir, f).len()).collect();
    assert_eq!(sizes.iter().sum::<usize>(), 27);
    assert!(sizes.iter().all(|&n| n == 9), "{sizes:?}");
    let run = dir.run(&["merge", "merged.jsonl", "s0.jsonl", "s1.jsonl", "s2.jsonl"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let merged = lines(&dir, "merged.jsonl");
    let mut want = ids(&lines(&dir, "all.jsonl"));
    want.sort_by_key(|id| natural(id));
    assert_eq!(ids(&merged), want, "exactly the missions of one run, in natural order");
    let order = ids(&merged);
    let at = |id: &str| order.iter().position(|x| x == id).unwrap();
    assert!(at("demo-7-2") < at("demo-7-10") && at("demo-7-9") < at("demo-7-10"), "{order:?}");
    // The summary and figure of the merged batch, as an unsharded run has.
    assert!(run.stdout.contains("27 missions") && run.stdout.contains("hops:"), "{}", run.stdout);
    assert!(std::fs::read_to_string(dir.file("merged.svg")).unwrap().starts_with("<svg"));
    // Merging copies lines byte for byte: one file merged is its own lines sorted by id.
    assert_eq!(dir.run(&["merge", "self.jsonl", "all.jsonl"]).code, 0);
    let mut own: Vec<String> = std::fs::read_to_string(dir.file("all.jsonl"))
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    own.sort_by_key(|l| {
        natural(serde_json::from_str::<serde_json::Value>(l).unwrap()["id"].as_str().unwrap())
    });
    let merged_self: Vec<String> = std::fs::read_to_string(dir.file("self.jsonl"))
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    assert_eq!(merged_self, own);
    // A Slurm array with a step: task 4 of 0-4:2 is shard 2 of 3.
    let env = [
        ("SLURM_ARRAY_TASK_ID", "4"),
        ("SLURM_ARRAY_TASK_MIN", "0"),
        ("SLURM_ARRAY_TASK_STEP", "2"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
    ];
    assert_eq!(dir.run_with_env(&["batch", "m.toml", "--out", "step.jsonl"], &env).code, 0);
    let mut a = ids(&lines(&dir, "step.jsonl"));
    let mut b = ids(&lines(&dir, "s2.jsonl"));
    a.sort();
    b.sort();
    assert_eq!(a, b);
    let strip = |v: &serde_json::Value| {
        let mut v = v.clone();
        v.as_object_mut().unwrap().remove("time_s");
        v
    };
    let mut all = lines(&dir, "all.jsonl");
    all.sort_by_key(|l| natural(l["id"].as_str().unwrap()));
    assert_eq!(
        merged.iter().map(strip).collect::<Vec<_>>(),
        all.iter().map(strip).collect::<Vec<_>>()
    );
}

#[test]
fn a_bad_manifest_stops_at_once_naming_the_key() {
    let dir = Dir::new();
    manifest(&dir, 5);
    let text = std::fs::read_to_string(dir.file("m.toml")).unwrap();
    for (name, bad, key) in [
        ("unknown", text.replace("count = 5", "count = 5\ncolour = 1"), "colour"),
        (
            "terrain",
            text.replacen("terrain = \"demo\"", "terrain = \"mars\"", 1),
            "mission[0].terrain",
        ),
        ("distance", text.replace("min_distance = 20.0", "min_distance = 80.0"), "generate[0]"),
        ("type", text.replace("count = 5", "count = \"five\""), "count"),
    ] {
        let file = format!("{name}.toml");
        dir.write(&file, &bad);
        let run = dir.run(&["batch", &file, "--out", "x.jsonl"]);
        assert_eq!(run.code, 2, "{name}: {}", run.stderr);
        assert!(run.stderr.contains(key) && run.stderr.contains(&file), "{name}: {}", run.stderr);
    }
    assert_eq!(dir.run(&["batch", "m.toml", "--out", "x.jsonl", "--shard", "3/3"]).code, 2);
    // An explicit id that a [[generate]] also makes.
    dir.write("dup.toml", &text.replace("id = \"m-001\"", "id = \"demo-7-3\""));
    let run = dir.run(&["batch", "dup.toml", "--out", "d.jsonl"]);
    assert_eq!(run.code, 2);
    assert!(run.stderr.contains("demo-7-3") && run.stderr.contains("twice"), "{}", run.stderr);
    // The ids are checked without making the missions: two explicit ones, two [[generate]]
    // entries with one terrain and seed; and ids that only look generated are not duplicates.
    let generate = &text[text.find("[[generate]]").unwrap()..];
    let twice = [
        ("explicit", text.replace("id = \"m-off\"", "id = \"m-001\""), "m-001"),
        (
            "generated",
            format!("{text}\n{}", generate.replace("count = 5", "count = 2")),
            "demo-7-0",
        ),
    ];
    for (name, bad, id) in twice {
        dir.write("dup.toml", &bad);
        let run = dir.run(&["batch", "dup.toml", "--out", &format!("{name}.jsonl")]);
        assert_eq!(run.code, 2, "{name}: {}", run.stderr);
        assert!(run.stderr.contains(id) && run.stderr.contains("twice"), "{name}: {}", run.stderr);
    }
    for id in ["demo-7-5", "demo-7-03", "demo-8-3", "demo-7-3-1"] {
        dir.write("ok.toml", &text.replace("id = \"m-001\"", &format!("id = \"{id}\"")));
        let out = format!("{id}.jsonl");
        assert_eq!(dir.run(&["batch", "ok.toml", "--out", &out]).code, 0, "{id}");
        assert!(ids(&lines(&dir, &out)).contains(&id.to_owned()), "{id}");
    }
}

#[test]
fn montecarlo_when_asked_replays_every_feasible_mission() {
    let dir = Dir::new();
    manifest(&dir, 3);
    let all = batch(&dir, "mc.jsonl", &["--montecarlo", "2"]);
    let mut replayed = 0;
    for l in &all {
        if l["status"] == "feasible" {
            let mc = &l["montecarlo"];
            assert_eq!(mc["runs"], 2, "{l}");
            assert_eq!(
                mc["median_error_m"].as_array().unwrap().len() as u64,
                l["hop_count"].as_u64().unwrap()
            );
            // Null when every last-hop trajectory flew off the terrain near the path.
            let last = &mc["final_error_m"];
            assert!(last.is_null() || last["median"].as_f64().unwrap() >= 0.0, "{l}");
            replayed += 1;
        } else {
            assert!(l.get("montecarlo").is_none(), "{l}");
        }
    }
    assert!(replayed >= 3, "{replayed}");
    let plain = dir.run(&["batch", "m.toml", "--out", "plain.jsonl"]);
    assert_eq!(plain.code, 0);
    assert!(lines(&dir, "plain.jsonl").iter().all(|l| l.get("montecarlo").is_none()));
}

#[test]
fn the_shard_count_belongs_to_the_batch() {
    let dir = Dir::new();
    manifest(&dir, 10);
    // The output's folder is made; the log says the shard, its missions and how to resume it.
    let run = batch_run(&dir, "res/deep/s0.jsonl", &["--shard", "0/3"]);
    says(
        &run,
        &[
            "shard 0/3 (from --shard) of m.toml: 4 of its 12 missions, 0 already in res/deep/s0.jsonl, 4 to run",
        ],
    );
    says(
        &run,
        &["to resume this run: saltus batch m.toml --out res/deep/s0.jsonl --shard 0/3 --resume"],
    );
    let record: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.file("res/deep/saltus-batch.json")).unwrap(),
    )
    .unwrap();
    assert_eq!((record["shards"].as_u64(), record["missions"].as_u64()), (Some(3), Some(12)));
    assert!(record["manifest"].as_str().unwrap().ends_with("m.toml"), "{record}");
    // Slurm task 2 re-run alone in an array of its own is task 0 of 1 to Slurm: refused, with
    // the shard of this batch it means.
    let alone = [
        ("SLURM_ARRAY_TASK_ID", "2"),
        ("SLURM_ARRAY_TASK_MIN", "2"),
        ("SLURM_ARRAY_TASK_COUNT", "1"),
    ];
    let run = dir.run_with_env(&["batch", "m.toml", "--out", "res/deep/s2.jsonl"], &alone);
    assert_eq!(run.code, 2, "{}", run.stderr);
    says(&run, &["has 3 shards", "pass --shard 2/3"]);
    assert!(!dir.file("res/deep/s2.jsonl").exists(), "nothing run");
    let run = dir.run(&["batch", "m.toml", "--out", "res/deep/s1.jsonl", "--shard", "1/4"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    // A Kubernetes index without its count is an error, not every mission in every pod.
    let run = dir.run_with_env(
        &["batch", "m.toml", "--out", "res/deep/s1.jsonl"],
        &[("JOB_COMPLETION_INDEX", "1")],
    );
    assert_eq!(run.code, 2, "{}", run.stderr);
    says(&run, &["SALTUS_SHARDS"]);
    let run = dir.run_with_env(
        &["batch", "m.toml", "--out", "res/deep/s1.jsonl"],
        &[("JOB_COMPLETION_INDEX", "1"), ("SALTUS_SHARDS", "3")],
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert_eq!(lines(&dir, "res/deep/s1.jsonl").len(), 4);
    // Another manifest into the same folder is another batch: refused.
    let text = std::fs::read_to_string(dir.file("m.toml")).unwrap();
    dir.write("other.toml", &text.replace("count = 10", "count = 11"));
    let run = dir.run(&["batch", "other.toml", "--out", "res/deep/s2.jsonl", "--shard", "2/3"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    says(&run, &["saltus-batch.json", "m.toml"]);
    // The same manifest grown since the batch started: refused too.
    dir.write("m.toml", &text.replace("count = 10", "count = 11"));
    let run = dir.run(&["batch", "m.toml", "--out", "res/deep/s2.jsonl", "--shard", "2/3"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    says(&run, &["had 12 missions", "13"]);
}

#[test]
fn merge_names_the_shards_to_resume_and_writes_nothing_until_complete() {
    let dir = Dir::new();
    manifest(&dir, 25);
    for i in 0..2 {
        let out = format!("r/shard-{i}.jsonl");
        let shard = format!("{i}/3");
        assert_eq!(dir.run(&["batch", "m.toml", "--out", &out, "--shard", &shard]).code, 0);
    }
    // Shard 2 was cancelled before it ran; shard 1 was killed mid-line.
    let full = std::fs::read_to_string(dir.file("r/shard-1.jsonl")).unwrap();
    let cut: usize = full.lines().take(8).map(|l| l.len() + 1).sum::<usize>() + 30;
    std::fs::write(dir.file("r/shard-1.jsonl"), &full[..cut]).unwrap();
    let run = dir.run(&["merge", "r/all.jsonl", "r/shard-0.jsonl", "r/shard-1.jsonl"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    says(&run, &["10 of the 27 missions"]);
    says(&run, &["shard 1/3: 1 of its 9 missions missing (r/shard-1.jsonl ends in a torn line)"]);
    says(&run, &["shard 2/3: 9 of its 9 missions missing"]);
    assert!(!dir.file("r/all.jsonl").exists(), "an incomplete merge writes nothing");
    // The commands it prints resume exactly what is missing.
    for line in run.stderr.lines().filter(|l| l.contains("missions missing")) {
        let command = line.split_once(": saltus ").unwrap().1;
        let args: Vec<&str> = command.split(' ').collect();
        let resumed = dir.run(&args);
        assert_eq!(resumed.code, 0, "{command}: {}", resumed.stderr);
    }
    let shards = ["r/shard-0.jsonl", "r/shard-1.jsonl", "r/shard-2.jsonl"];
    let run = dir.run(&[&["merge", "r/all.jsonl"][..], &shards].concat());
    assert_eq!(run.code, 0, "{}", run.stderr);
    says(&run, &["every mission of"]);
    assert_eq!(lines(&dir, "r/all.jsonl").len(), 27);
    // A shard given twice is a mission twice.
    let run =
        dir.run(&["merge", "r/x.jsonl", "r/shard-0.jsonl", "r/shard-0.jsonl", "r/shard-1.jsonl"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    says(&run, &["is in both"]);
    // Without the record, --manifest says what to expect; missions are named.
    std::fs::remove_file(dir.file("r/saltus-batch.json")).unwrap();
    let run = dir.run(&["merge", "--manifest", "m.toml", "r/y.jsonl", "r/shard-0.jsonl"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    says(&run, &["18 of the 27 missions", "missing: "]);
    // The shards of another batch.
    let text = std::fs::read_to_string(dir.file("m.toml")).unwrap();
    dir.write("few.toml", &text.replace("count = 25", "count = 2"));
    let run = dir.run(&[&["merge", "--manifest", "few.toml", "r/z.jsonl"][..], &shards].concat());
    assert_eq!(run.code, 2, "{}", run.stderr);
    says(&run, &["is not a mission of few.toml"]);
    // Without a manifest or a record, a torn shard still fails.
    std::fs::write(dir.file("r/torn.jsonl"), &full[..cut]).unwrap();
    let run = dir.run(&["merge", "r/t.jsonl", "r/torn.jsonl"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    says(&run, &["torn line"]);
}

#[test]
fn corridors_give_the_lines_of_a_whole_load_to_the_bit() {
    // `--corridors` reads every GeoTIFF by its missions' corridors (without it only one over
    // the whole-read limit is): every line as a whole load's, digit for digit, but the time.
    let dir = Dir::new();
    let z = |c: u32, r: u32| {
        let (x, y) = (f64::from(c), f64::from(r));
        (2.0 * (x / 19.0).sin() * (y / 27.0).cos() + 0.6 * (x / 6.0 + y / 9.0).sin()) as f32
    };
    std::fs::write(dir.file("hills.tif"), crate::terrain::tiff(320, 240, 1, z)).unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    dir.write(
        "m.toml",
        &format!(
            "scenario = \"{root}/configs/demo.toml\"\n\
             terrain = [{{ id = \"hills\", path = \"hills.tif\" }}]\n\
             generate = [{{ terrain = \"hills\", count = 40, seed = 5, min_distance = 20.0, \
             max_distance = 70.0 }}]\n"
        ),
    );
    let mut runs = Vec::new();
    for (out, extra) in [("whole.jsonl", None), ("corridors.jsonl", Some("--corridors"))] {
        let mut options = vec!["--montecarlo", "20"];
        options.extend(extra);
        let mut l = batch(&dir, out, &options);
        l.sort_by_key(|l| natural(l["id"].as_str().unwrap()));
        for line in &mut l {
            line.as_object_mut().unwrap().remove("time_s");
        }
        runs.push(l);
    }
    assert_eq!(ids(&runs[0]), ids(&runs[1]));
    for (a, b) in runs[0].iter().zip(&runs[1]) {
        assert_eq!(a, b, "{}", a["id"]);
    }
    let feasible = runs[0].iter().filter(|l| l["status"] == "feasible").count();
    assert!(feasible >= 12, "{feasible} feasible of 40: {:?}", runs[0]);
}
