//! The batch library's API on the demo terrain: missions drawn from a seed, shards and their
//! merge, typed errors.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use saltus_batch::{
    Batch, BatchError, Line, MissionSpec, Output, Shard, Status, done, merge, read_complete,
};

/// A manifest of two explicit missions (one off the terrain) and `count` generated with `seed`
/// on the demo DEM, written into `dir`.
fn manifest(dir: &Path, name: &str, count: usize, seed: u64) -> PathBuf {
    let root = saltus_testkit::repo_root().display().to_string();
    let path = dir.join(name);
    std::fs::write(
        &path,
        format!(
            r#"scenario = "{root}/configs/demo.toml"
terrain = [{{ id = "demo", path = "{root}/assets/terrain/demo.asc" }}]
mission = [
  {{ id = "m-001", terrain = "demo", start = [5.5, 30.5, 0.09], goal = [115.5, 30.5, 3.43] }},
  {{ id = "m-off", terrain = "demo", start = [5.5, 30.5, 0.09], goal = [215.5, 30.5, 3.43] }},
]
generate = [{{ terrain = "demo", count = {count}, seed = {seed}, min_distance = 20.0, max_distance = 40.0 }}]
"#
        ),
    )
    .expect("manifest written");
    path
}

fn missions(batch: &Batch) -> Vec<MissionSpec> {
    batch.missions().iter().map(|m| m.expect("drawn")).collect()
}

#[test]
fn generated_missions_are_the_same_for_a_seed_and_differ_with_it() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let a = Batch::load(&manifest(dir.path(), "a.toml", 6, 7)).expect("valid");
    let b = Batch::load(&manifest(dir.path(), "b.toml", 6, 7)).expect("valid");
    let c = Batch::load(&manifest(dir.path(), "c.toml", 6, 8)).expect("valid");
    let (ma, mb, mc) = (missions(&a), missions(&b), missions(&c));
    assert_eq!(ma.len(), 8);
    assert_eq!(a.missions().len(), 8);
    assert_eq!(ma, mb, "one seed, one set of missions");
    // Drawn twice from one batch: the same again (a batch draws them anew as it runs them).
    assert_eq!(ma, missions(&a));
    let ids: Vec<&str> = ma.iter().map(|m| m.id.as_str()).collect();
    assert_eq!(
        ids,
        ["m-001", "m-off", "demo-7-0", "demo-7-1", "demo-7-2", "demo-7-3", "demo-7-4", "demo-7-5"]
    );
    assert_eq!(ma[..2], mc[..2], "explicit missions do not depend on the seed");
    for (x, y) in ma[2..].iter().zip(&mc[2..]) {
        let moved = (x.start[0] - y.start[0]).hypot(x.start[1] - y.start[1]);
        assert!(moved > 1e-6, "{} and {} start at one place", x.id, y.id);
    }
    for m in &ma[2..] {
        let d = (m.goal[0] - m.start[0]).hypot(m.goal[1] - m.start[1]);
        assert!((20.0..=40.0).contains(&d), "{}: {d} m apart", m.id);
        let t = &a.terrains[m.terrain];
        let on = |p: [f64; 3]| {
            t.height_at(p[0], p[1]).expect("read").is_some_and(|z| (z - p[2]).abs() < 1e-9)
        };
        assert!(on(m.start) && on(m.goal), "{}: both ends on the surface", m.id);
    }
}

#[test]
fn a_bad_manifest_is_refused_by_kind() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let far = manifest(dir.path(), "far.toml", 2, 7);
    let text = std::fs::read_to_string(&far).expect("read");
    std::fs::write(
        &far,
        text.replace("max_distance = 40.0", "max_distance = 4000.0")
            .replace("min_distance = 20.0", "min_distance = 2000.0"),
    )
    .expect("written");
    match Batch::load(&far) {
        Err(BatchError::Draw { source, .. }) => assert_eq!((source.entry, source.n), (0, 0)),
        other => panic!("expected Draw, got {other:?}"),
    }
    let dup = manifest(dir.path(), "dup.toml", 3, 7);
    let text = std::fs::read_to_string(&dup).expect("read");
    std::fs::write(&dup, text.replace("id = \"m-off\"", "id = \"demo-7-2\"")).expect("written");
    assert!(
        matches!(Batch::load(&dup), Err(BatchError::DuplicateId { id, .. }) if id == "demo-7-2")
    );
    assert!(matches!(Batch::load(&dir.path().join("none.toml")), Err(BatchError::Manifest { .. })));
}

/// Runs `shard` of `batch` into `out` on one thread, as `saltus batch` does (a shard agrees
/// with the record beside its output first); the lines written.
fn run(batch: &Batch, shard: Option<Shard>, out: &Path) -> Vec<Line> {
    if let Some(sh) = shard {
        saltus_batch::agree_on_record(&batch.path, out, sh, batch.missions().len())
            .expect("one batch");
    }
    let before = done(out, false).expect("a new output");
    let output = Output::open(out, &before).expect("opened");
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a pool");
    let tally = pool
        .install(|| batch.run(batch.todo(shard, &before.ids), None, &output, &|| {}))
        .expect("ran");
    let c = read_complete(out).expect("readable");
    let lines: Vec<Line> =
        c.lines.iter().map(|l| saltus_batch::parse_line(out, l).expect("a line")).collect();
    assert_eq!(
        tally.count(Status::Feasible)
            + tally.count(Status::Infeasible)
            + tally.count(Status::Error),
        lines.len()
    );
    lines
}

/// A line without its wall time, which differs from run to run.
fn timeless(mut l: Line) -> Line {
    l.time_s = 0.0;
    l
}

#[test]
fn the_merge_of_the_shards_is_the_unsharded_batch() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let path = manifest(dir.path(), "m.toml", 9, 7);
    let batch = Batch::load(&path).expect("valid");
    let whole = run(&batch, None, &dir.path().join("whole.jsonl"));
    assert_eq!(whole.len(), 11);
    let off = whole.iter().find(|l| l.id == "m-off").expect("the mission off the terrain");
    assert_eq!(off.status, Status::Error);
    assert!(off.reason.as_deref().is_some_and(|r| r.contains("outside the terrain")), "{off:?}");

    let shards: Vec<PathBuf> =
        (0..3).map(|i| dir.path().join(format!("shard-{i}.jsonl"))).collect();
    let mut held = BTreeSet::new();
    for (i, out) in shards.iter().enumerate() {
        let shard = Shard::new(i, 3).expect("a shard");
        let lines = run(&batch, Some(shard), out);
        assert_eq!(lines.len(), shard.size(11));
        for l in lines {
            assert!(held.insert(l.id.clone()), "{} in two shards", l.id);
        }
    }
    // Given in another order: the merge is in the natural order of the ids whatever it is.
    let given = [shards[2].clone(), shards[0].clone(), shards[1].clone()];
    let merged = merge(&given, Some(&path), &dir.path().join("merged.jsonl")).expect("complete");
    assert_eq!(merged.tally.missions(), 11);
    assert!(merged.warnings.is_empty(), "{:?}", merged.warnings);
    let lines: Vec<Line> =
        merged.text.lines().map(|t| serde_json::from_str(t).expect("a line")).collect();
    let mut want: Vec<Line> = whole.into_iter().map(timeless).collect();
    want.sort_by(|a, b| saltus_batch::natural_cmp(&a.id, &b.id));
    assert_eq!(lines.into_iter().map(timeless).collect::<Vec<_>>(), want);
    let order: Vec<&str> = want.iter().map(|l| l.id.as_str()).collect();
    assert_eq!(order[..4], ["demo-7-0", "demo-7-1", "demo-7-2", "demo-7-3"]);
    assert_eq!(order[8..], ["demo-7-8", "m-001", "m-off"]);
    // The lines are the shards' bytes, not numbers printed again.
    for line in merged.text.lines() {
        assert!(
            shards
                .iter()
                .any(|s| { std::fs::read_to_string(s).expect("read").lines().any(|l| l == line) })
        );
    }

    // One shard missing: nothing merged, and the report says which.
    let missing = merge(&given[..2], Some(&path), &dir.path().join("merged.jsonl"));
    match missing {
        Err(BatchError::Incomplete { missing, report }) => {
            assert_eq!(missing, Shard::new(1, 3).expect("a shard").size(11));
            assert!(report.contains("--shard 1/3 --resume"), "{report}");
        }
        other => panic!("expected Incomplete, got {other:?}"),
    }
    assert!(matches!(
        merge(&[shards[0].clone(), shards[0].clone()], Some(&path), &dir.path().join("x.jsonl")),
        Err(BatchError::Twice { .. })
    ));
    let other = manifest(dir.path(), "other.toml", 9, 8);
    assert!(matches!(
        merge(&given, Some(&other), &dir.path().join("x.jsonl")),
        Err(BatchError::Unknown { .. })
    ));
}

#[test]
fn a_resumed_run_runs_only_what_is_missing() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let path = manifest(dir.path(), "m.toml", 4, 7);
    let batch = Batch::load(&path).expect("valid");
    let out = dir.path().join("r.jsonl");
    let all = run(&batch, None, &out);
    // Keep two lines and a torn third, as a killed run leaves them.
    let text = std::fs::read_to_string(&out).expect("read");
    let kept: Vec<&str> = text.lines().take(2).collect();
    std::fs::write(
        &out,
        format!("{}\n{}\n{}", kept[0], kept[1], &text.lines().nth(2).expect("a third")[..20]),
    )
    .expect("written");
    let before = done(&out, true).expect("resumable");
    assert_eq!(before.ids.len(), 2);
    let todo: Vec<String> = batch.todo(None, &before.ids).map(|m| m.expect("drawn").id).collect();
    assert_eq!(todo.len(), all.len() - 2);
    assert!(todo.iter().all(|id| !before.ids.contains(id)));
    let output = Output::open(&out, &before).expect("opened");
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a pool");
    let tally = pool
        .install(|| batch.run(batch.todo(None, &before.ids), None, &output, &|| {}))
        .expect("ran");
    let c = read_complete(&out).expect("readable");
    assert!(!c.torn);
    let mut ids: Vec<String> =
        c.lines.iter().map(|l| saltus_batch::parse_line(&out, l).expect("a line").id).collect();
    ids.sort();
    let mut want: Vec<String> = all.iter().map(|l| l.id.clone()).collect();
    want.sort();
    assert_eq!(ids, want, "every mission once");
    let summary = saltus_batch::summary(&before.tally.merged(tally));
    assert!(summary.starts_with(&format!("{} missions:", all.len())), "{summary}");
}
