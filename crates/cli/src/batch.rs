//! `saltus batch MANIFEST.toml --out RESULTS.jsonl [--jobs N] [--shard I/N] [--resume]` (the
//! merge of its shards is `merge.rs`).
//!
//! Each mission becomes one JSON line, written whole and flushed as the mission finishes; a
//! run killed at any moment leaves at most one torn last line, which `--resume` cuts off
//! before it skips every id already there.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::io::{IsTerminal as _, Write as _};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context as _, bail};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rayon::prelude::*;
use saltus_format::batch::{BatchRecord, RECORD_NAME};
use saltus_format::manifest::{self, Manifest};
use saltus_format::scenario::Scenario;
use saltus_terrain::{LoadOptions, Terrain, raster::PngScale};
use serde::{Deserialize, Serialize};

use saltus_mission::{objective_risk, plan_checked, slice_and_chain};

/// Arguments of `saltus batch`.
#[derive(clap::Args)]
pub struct BatchArgs {
    /// The manifest (TOML).
    manifest: PathBuf,
    /// The results, one JSON line per mission (appended).
    #[arg(long)]
    out: PathBuf,
    /// Threads (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Run shard I of N (0-based), a deterministic 1/N of the missions; default from
    /// SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT or JOB_COMPLETION_INDEX/SALTUS_SHARDS.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Skip missions whose id the output already holds (after cutting a torn last line).
    #[arg(long)]
    resume: bool,
    /// Also replay every feasible mission open loop this many times (the scenario's
    /// [montecarlo] settings otherwise), adding `montecarlo` to its line.
    #[arg(long, value_name = "RUNS")]
    montecarlo: Option<usize>,
}

/// The open-loop replay of a mission, as its line gives it.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct MonteCarloSummary {
    runs: usize,
    seed: u64,
    /// Median landing error of every hop, in order, m.
    median_error_m: Vec<Option<f64>>,
    /// The distribution of the last landing's error, m.
    final_error_m: Option<saltus_montecarlo::Stats>,
    failures: BTreeMap<String, u64>,
}

/// One mission to run.
#[derive(Clone, Debug)]
pub(crate) struct Mission {
    pub(crate) id: String,
    terrain: usize,
    start: [f64; 3],
    goal: [f64; 3],
}

/// One line of the results.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct Line {
    pub(crate) id: String,
    terrain: String,
    start: [f64; 3],
    goal: [f64; 3],
    status: String,
    hop_count: Option<usize>,
    total_takeoff_speed: Option<f64>,
    points_per_segment: Option<usize>,
    time_s: f64,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    reason: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    montecarlo: Option<MonteCarloSummary>,
}

/// The shard a run does: `index` of `count`, and where that came from.
#[derive(Clone, Copy, Debug)]
struct Shard {
    index: usize,
    count: usize,
    /// `--shard`, or the environment variables it was read from.
    source: &'static str,
}

/// The shard from the argument or the environment of a cluster job array; `None` for a run of
/// the whole batch.
fn shard(arg: Option<&str>) -> anyhow::Result<Option<Shard>> {
    // A variable that is set must hold a whole number: a typo would otherwise run every
    // mission in every task.
    let env = |k: &str| -> anyhow::Result<Option<usize>> {
        match std::env::var(k) {
            Ok(v) => v.trim().parse::<usize>().map(Some).with_context(|| {
                format!("the environment variable {k} = {v:?} is not a whole number")
            }),
            Err(std::env::VarError::NotPresent) => Ok(None),
            Err(e) => Err(e).with_context(|| format!("the environment variable {k}")),
        }
    };
    let (index, count, source) = if let Some(a) = arg {
        let (i, n) =
            a.split_once('/').with_context(|| format!("--shard: expected I/N, got {a:?}"))?;
        let parse = |s: &str| {
            s.trim()
                .parse::<usize>()
                .with_context(|| format!("--shard: {s:?} is not a whole number"))
        };
        (parse(i)?, parse(n)?, "--shard")
    } else if let (Some(id), Some(count)) =
        (env("SLURM_ARRAY_TASK_ID")?, env("SLURM_ARRAY_TASK_COUNT")?)
    {
        let min = env("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let step = env("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
        if id < min || (id - min) % step != 0 {
            bail!(
                "Slurm task {id} is not on the array's range {min} + k * {step}: a sparse array needs --shard I/N"
            );
        }
        ((id - min) / step, count, "SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT")
    } else if let Some(id) = env("JOB_COMPLETION_INDEX")? {
        // Without the count every pod would run every mission.
        let count = env("SALTUS_SHARDS")?.with_context(|| {
            format!(
                "JOB_COMPLETION_INDEX = {id} is set (a Kubernetes Indexed Job) but SALTUS_SHARDS \
                 is not: set SALTUS_SHARDS to the Job's completions, or pass --shard I/N"
            )
        })?;
        (id, count, "JOB_COMPLETION_INDEX and SALTUS_SHARDS")
    } else {
        return Ok(None);
    };
    if count == 0 || index >= count {
        bail!("shard {index}/{count} (from {source}): expected 0 <= I < N");
    }
    Ok(Some(Shard { index, count, source }))
}

/// The missions of a manifest in a stable order (explicit ones, then each `[[generate]]`),
/// made one at a time as they are needed: a batch never holds them all.
pub(crate) struct Missions<'a> {
    manifest: &'a Manifest,
    terrains: &'a [Terrain],
    index: BTreeMap<&'a str, usize>,
}

impl<'a> Missions<'a> {
    pub(crate) fn new(manifest: &'a Manifest, terrains: &'a [Terrain]) -> Self {
        let index = manifest.terrains.iter().enumerate().map(|(i, t)| (t.id.as_str(), i)).collect();
        Self { manifest, terrains, index }
    }

    pub(crate) fn len(&self) -> usize {
        self.manifest.missions.len() + self.manifest.generate.iter().map(|g| g.count).sum::<usize>()
    }

    /// Every mission, in order.
    ///
    /// # Errors
    /// (Per item) when a `[[generate]]` entry cannot draw a start and goal both on its terrain.
    pub(crate) fn iter(&self) -> impl Iterator<Item = anyhow::Result<Mission>> + Send + '_ {
        let explicit = self.manifest.missions.iter().map(|e| {
            Ok(Mission {
                id: e.id.clone(),
                terrain: self.index[e.terrain.as_str()],
                start: e.start,
                goal: e.goal,
            })
        });
        let generated = self.manifest.generate.iter().enumerate().flat_map(move |(gi, g)| {
            let t = self.index[g.terrain.as_str()];
            let mut rng = ChaCha12Rng::seed_from_u64(g.seed);
            (0..g.count).map(move |n| draw(gi, g, (t, &self.terrains[t]), n, &mut rng))
        });
        explicit.chain(generated)
    }

    /// The first id that two missions share. Generated ids are `<terrain>-<seed>-<n>`, read
    /// from the right (seed and n have no dashes): two `[[generate]]` entries share ids only
    /// when they share terrain and seed, and an explicit id is generated when it reads as one
    /// of theirs with n under the count.
    fn duplicate(&self) -> Option<String> {
        let mut explicit = BTreeSet::new();
        if let Some(e) = self.manifest.missions.iter().find(|e| !explicit.insert(e.id.as_str())) {
            return Some(e.id.clone());
        }
        let live: Vec<_> = self.manifest.generate.iter().filter(|g| g.count > 0).collect();
        for (i, g) in live.iter().enumerate() {
            if live[..i].iter().any(|h| h.terrain == g.terrain && h.seed == g.seed) {
                return Some(format!("{}-{}-0", g.terrain, g.seed));
            }
        }
        explicit
            .into_iter()
            .find(|id| {
                let mut parts = id.rsplitn(3, '-');
                let (Some(n), Some(seed), Some(terrain)) =
                    (parts.next(), parts.next(), parts.next())
                else {
                    return false;
                };
                live.iter().any(|g| {
                    g.terrain == terrain
                        && g.seed.to_string() == seed
                        && n.parse::<usize>().is_ok_and(|k| k < g.count && k.to_string() == n)
                })
            })
            .map(str::to_owned)
    }
}

/// Mission `n` of `[[generate]]` entry `gi`: draws until both ends lie on the surface; a
/// terrain too small for the distances (or too full of holes) is an error of the manifest.
fn draw(
    gi: usize,
    g: &manifest::GenerateEntry,
    (t, terrain): (usize, &Terrain),
    n: usize,
    rng: &mut ChaCha12Rng,
) -> anyhow::Result<Mission> {
    let (x0, x1, y0, y1) = terrain.extent();
    for _ in 0..1000 {
        let (sx, sy) = (rng.random_range(x0..=x1), rng.random_range(y0..=y1));
        let d = rng.random_range(g.min_distance..=g.max_distance);
        let a = rng.random_range(0.0..std::f64::consts::TAU);
        let (gx, gy) = (sx + d * a.cos(), sy + d * a.sin());
        if let (Some(sz), Some(gz)) = (terrain.height_at(sx, sy), terrain.height_at(gx, gy)) {
            let id = format!("{}-{}-{n}", g.terrain, g.seed);
            return Ok(Mission { id, terrain: t, start: [sx, sy, sz], goal: [gx, gy, gz] });
        }
    }
    bail!(
        "generate[{gi}] (terrain `{}`): mission {n} found no start and goal {} to {} m apart both \
         on the terrain in 1000 draws (it spans x {x0} to {x1} m, y {y0} to {y1} m): shorten the \
         distances or use a larger terrain",
        g.terrain,
        g.min_distance,
        g.max_distance
    )
}

/// Plans one mission: its line.
fn run_one(
    scenario: &Scenario,
    terrain: &Terrain,
    entry: &manifest::TerrainEntry,
    m: &Mission,
    montecarlo: Option<usize>,
) -> Line {
    let t0 = Instant::now();
    let mut s = scenario.clone();
    (s.start, s.goal) = (m.start, m.goal);
    s.terrain.clone_from(&entry.path);
    let mut summary = None;
    let result = (|| -> anyhow::Result<saltus_chta::Plan> {
        let (cut, chain) = slice_and_chain(&s, terrain)?;
        let plan = plan_checked(&s, terrain, &cut, &chain, objective_risk(&s))?;
        if let (true, Some(runs)) = (plan.is_feasible(), montecarlo) {
            summary = Some(replay(&s, terrain, &cut, &plan, runs)?);
        }
        Ok(plan)
    })();
    let mut line = Line {
        id: m.id.clone(),
        terrain: entry.id.clone(),
        start: m.start,
        goal: m.goal,
        status: String::new(),
        hop_count: None,
        total_takeoff_speed: None,
        points_per_segment: None,
        time_s: 0.0,
        reason: None,
        montecarlo: None,
    };
    match result {
        Ok(plan) => {
            line.points_per_segment = Some(plan.points_per_segment);
            match &plan.outcome {
                saltus_chta::Outcome::Feasible(h) => {
                    line.status = "feasible".to_owned();
                    line.hop_count = Some(h.len());
                    line.total_takeoff_speed = Some(plan.total_takeoff_speed());
                }
                saltus_chta::Outcome::Infeasible(u) => {
                    line.status = "infeasible".to_owned();
                    line.reason = Some(saltus_format::plan::reason(u));
                }
                saltus_chta::Outcome::Unsafe(u) => {
                    line.status = "infeasible".to_owned();
                    line.reason = Some(saltus_format::plan::unsafe_reason(u));
                }
            }
        }
        Err(e) => {
            line.status = "error".to_owned();
            line.reason = Some(format!("{e:#}"));
        }
    }
    line.montecarlo = summary;
    line.time_s = t0.elapsed().as_secs_f64();
    line
}

/// The open-loop replay of one mission's plan.
fn replay(
    s: &Scenario,
    terrain: &Terrain,
    cut: &saltus_slice::Slice,
    plan: &saltus_chta::Plan,
    runs: usize,
) -> anyhow::Result<MonteCarloSummary> {
    let config = saltus_mission::montecarlo_config(s, None, Some(runs));
    let hops = saltus_lift::lift(plan, cut, s.gravity);
    let cast = saltus_collision::TerrainCheck::around(terrain, cut, 30.0)?;
    let world = saltus_montecarlo::World {
        terrain,
        cast: &cast,
        gravity: s.gravity,
        rule: &s.rules.forward,
    };
    let open = saltus_montecarlo::open_loop(&world, &hops, &config, &|| {})
        .map_err(|e| crate::Internal(format!("open loop: {e}")))?;
    let failures = open.failures.iter().map(|(k, n)| (k.to_string(), *n)).collect();
    Ok(MonteCarloSummary {
        runs,
        seed: config.seed,
        median_error_m: open.landings.iter().map(|l| l.error_m.map(|e| e.median)).collect(),
        final_error_m: open.landings.last().and_then(|l| l.error_m),
        failures,
    })
}

/// The complete lines of a results file: (line number, text), where they end in bytes, and
/// whether a torn last line follows them (a run killed mid-write).
pub(crate) struct Complete {
    pub(crate) lines: Vec<(usize, String)>,
    end: u64,
    pub(crate) torn: bool,
}

pub(crate) fn read_complete(path: &Path) -> anyhow::Result<Complete> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    // Bytes, not a string: a torn line may end inside a multi-byte character.
    let end = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let text = std::str::from_utf8(&bytes[..end])
        .with_context(|| format!("{}: the results are not UTF-8", path.display()))?;
    let lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.is_empty())
        .map(|(n, l)| (n + 1, l.to_owned()))
        .collect();
    Ok(Complete { lines, end: end as u64, torn: end < bytes.len() })
}

/// Parses one complete line of `path`.
pub(crate) fn parse<T: serde::de::DeserializeOwned>(
    path: &Path,
    (n, text): &(usize, String),
) -> anyhow::Result<T> {
    serde_json::from_str(text)
        .with_context(|| format!("{}: line {n} is not a result line", path.display()))
}

fn load_terrains(m: &Manifest) -> anyhow::Result<Vec<Terrain>> {
    m.terrains
        .iter()
        .map(|t| {
            let png = t.raster.map(|r| PngScale {
                cell_size_m: r.cell_size,
                z_scale_m: r.z_scale,
                z_offset_m: r.z_offset,
            });
            Terrain::load(&t.path, &LoadOptions { png })
                .with_context(|| format!("terrain `{}`", t.id))
        })
        .collect()
}

/// The manifest at `path`, its terrains and every mission it makes, each id once.
pub(crate) fn load_batch(path: &Path) -> anyhow::Result<(Manifest, Vec<Terrain>)> {
    let m = manifest::read(path).with_context(|| format!("invalid manifest {}", path.display()))?;
    let terrains = load_terrains(&m)?;
    let missions = Missions::new(&m, &terrains);
    if let Some(dup) = missions.duplicate() {
        bail!(
            "invalid manifest {}: mission id `{dup}` appears twice (explicit and generated ids must differ)",
            path.display(),
        );
    }
    // Every draw once, before any mission runs: a bad [[generate]] stops the batch here.
    for mission in missions.iter() {
        mission.with_context(|| format!("invalid manifest {}", path.display()))?;
    }
    Ok((m, terrains))
}

/// A sharded run that does not belong to the batch recorded beside its output.
#[derive(Debug, thiserror::Error)]
enum RecordError {
    #[error(
        "{record}: the batch in this folder runs the manifest {recorded}, not {this}: give \
         another batch another output folder"
    )]
    Manifest { record: String, recorded: String, this: String },
    #[error(
        "{record}: the batch of {manifest} in this folder has {recorded} shards, but this run is \
         shard {index}/{count} (from {from}); {hint}"
    )]
    ShardCount {
        record: String,
        manifest: String,
        recorded: usize,
        index: usize,
        count: usize,
        from: &'static str,
        hint: String,
    },
    #[error(
        "{record}: the batch of {manifest} had {recorded} missions, the manifest now makes \
         {now}: it changed since the batch started; give the new batch another output folder"
    )]
    Missions { record: String, manifest: String, recorded: usize, now: usize },
}

/// Reads the record at `path`, `None` when there is none.
pub(crate) fn read_record(path: &Path) -> anyhow::Result<Option<BatchRecord>> {
    match std::fs::read_to_string(path) {
        Ok(text) => Ok(Some(
            saltus_format::batch::parse(&text)
                .with_context(|| format!("invalid batch record {}", path.display()))?,
        )),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e).with_context(|| format!("cannot read {}", path.display())),
    }
}

/// The record beside `out`: the one there, or `want` written there whole if there is none yet
/// (shards that start together race for it; exactly one wins).
fn record_beside(out: &Path, want: &BatchRecord) -> anyhow::Result<(PathBuf, BatchRecord)> {
    let path = saltus_format::batch::record_path(out);
    if let Some(r) = read_record(&path)? {
        return Ok((path, r));
    }
    let io = |source| crate::Io { what: path.display().to_string(), source };
    let tmp = path.with_file_name(format!(".{RECORD_NAME}.{}.tmp", std::process::id()));
    crate::write_output(&tmp, want.to_json().as_bytes())?;
    // A hard link never replaces a file: the first shard's record stays.
    let linked = std::fs::hard_link(&tmp, &path);
    let _ = std::fs::remove_file(&tmp);
    match linked {
        Ok(()) => Ok((path, want.clone())),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            let r = read_record(&path)?.with_context(|| format!("{} vanished", path.display()))?;
            Ok((path, r))
        }
        Err(e) => Err(io(e).into()),
    }
}

/// Checks that this shard belongs to the batch recorded beside its output (writing the record
/// if this is the batch's first shard).
fn agree_on_record(
    manifest: &Path,
    out: &Path,
    sh: Shard,
    missions: usize,
) -> anyhow::Result<BatchRecord> {
    let abs = std::fs::canonicalize(manifest)
        .with_context(|| format!("cannot resolve {}", manifest.display()))?;
    if abs.to_str().is_none() {
        bail!("{}: a batch's manifest path must be UTF-8 to be recorded", abs.display());
    }
    let want = BatchRecord { manifest: abs, shards: sh.count, missions };
    let (path, found) = record_beside(out, &want)?;
    let record = path.display().to_string();
    let manifest = found.manifest.display().to_string();
    if found.manifest != want.manifest {
        return Err(RecordError::Manifest {
            record,
            recorded: manifest,
            this: want.manifest.display().to_string(),
        }
        .into());
    }
    if found.shards != want.shards {
        // A Slurm task re-run alone is task 0 of an array of its own: its own id is the shard.
        let task = std::env::var("SLURM_ARRAY_TASK_ID").ok().and_then(|v| v.trim().parse().ok());
        let index = if sh.source == "--shard" { sh.index } else { task.unwrap_or(sh.index) };
        let hint = if index < found.shards {
            format!("pass --shard {index}/{} to run that shard of this batch", found.shards)
        } else {
            format!("this batch's shards are 0 to {}", found.shards - 1)
        };
        return Err(RecordError::ShardCount {
            record,
            manifest,
            recorded: found.shards,
            index: sh.index,
            count: sh.count,
            from: sh.source,
            hint,
        }
        .into());
    }
    if found.missions != want.missions {
        return Err(RecordError::Missions {
            record,
            manifest,
            recorded: found.missions,
            now: want.missions,
        }
        .into());
    }
    Ok(found)
}

/// `text` quoted for a POSIX shell where it needs to be.
pub(crate) fn shell_word(text: &str) -> String {
    let plain = !text.is_empty()
        && text.chars().all(|c| c.is_ascii_alphanumeric() || "_./-=:,+@%".contains(c));
    if plain { text.to_owned() } else { format!("'{}'", text.replace('\'', r"'\''")) }
}

/// The command that resumes a batch run (relative paths as given, from the same folder).
pub(crate) fn resume_command(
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

/// Runs `saltus batch`.
pub fn run(args: &BatchArgs) -> anyhow::Result<ExitCode> {
    let (m, terrains) = load_batch(&args.manifest)?;
    let missions = Missions::new(&m, &terrains);
    let total = missions.len();
    let shard = shard(args.shard.as_deref())?;
    if let Some(dir) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        crate::create_output_dir(dir)?;
    }
    // Before the output is read: a second run on it stops here, naming the first.
    let lock = crate::guard::OutputLock::take(
        &args.out,
        "wait for it to finish, or stop it and run this batch again with --resume",
    )?;
    if let Some(sh) = shard {
        agree_on_record(&args.manifest, &args.out, sh, total)?;
    }
    let (index, count) = shard.map_or((0, 1), |s| (s.index, s.count));
    // What the output holds already: its ids and their part of the summary.
    let mut done = Tally::default();
    let mut seen: BTreeSet<String> = BTreeSet::new();
    let keep = if args.resume && args.out.exists() {
        let c = read_complete(&args.out)?;
        for l in &c.lines {
            let line = parse::<Line>(&args.out, l)?;
            done.add(&line);
            seen.insert(line.id);
        }
        c.end
    } else {
        if !args.resume && std::fs::metadata(&args.out).is_ok_and(|md| md.len() > 0) {
            bail!("{} exists: use --resume to add to it, or another --out", args.out.display());
        }
        0
    };
    // This shard's missions still to run, made again as they are run (load_batch drew each
    // once already: a draw cannot fail here).
    let todo = || {
        missions
            .iter()
            .enumerate()
            .filter(move |(i, _)| i % count == index)
            .map(|(_, x)| x)
            .filter(|x| x.as_ref().map_or(true, |x| !seen.contains(&x.id)))
    };
    let mine = (0..total).filter(|i| i % count == index).count();
    let to_run = todo().count();
    let what = shard.map_or_else(
        || format!("the whole batch of {}", args.manifest.display()),
        |s| {
            format!(
                "shard {}/{} (from {}) of {}",
                s.index,
                s.count,
                s.source,
                args.manifest.display()
            )
        },
    );
    eprintln!(
        "saltus: {what}: {} of its {} missions, {} already in {}, {} to run\n\
         saltus: to resume this run: {}",
        mine,
        total,
        mine - to_run,
        args.out.display(),
        to_run,
        resume_command(
            &args.manifest,
            &args.out,
            shard.map(|s| (s.index, s.count)),
            args.montecarlo
        )
    );
    let io = |source| crate::Io { what: args.out.display().to_string(), source };
    let file = std::fs::OpenOptions::new().create(true).append(true).open(&args.out).map_err(io)?;
    // Cut a torn last line left by a killed run.
    file.set_len(keep).map_err(io)?;
    let file = Mutex::new(file);
    let bar = if std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(to_run as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} missions, {per_sec}, ETA {eta}",
        ) {
            b.set_style(style);
        }
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let threads = args.jobs.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the threads")?;
    let signals = crate::guard::Signals::catch()?;
    let finished = AtomicBool::new(false);
    let resume = resume_command(
        &args.manifest,
        &args.out,
        shard.map(|s| (s.index, s.count)),
        args.montecarlo,
    );
    let written: anyhow::Result<Tally> = std::thread::scope(|scope| {
        // On SIGINT or SIGTERM: wait for the line being written (the file's mutex), then stop
        // with every finished line whole in the file and the missions in flight dropped.
        scope.spawn(|| {
            while !finished.load(Ordering::SeqCst) {
                if let Some(sig) = signals.caught() {
                    let _writing = file.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                    bar.finish_and_clear();
                    eprintln!(
                        "saltus: interrupted by {}: {} holds every mission finished before it, \
                         the ones in flight were dropped\nsaltus: to finish the batch: {resume}",
                        crate::guard::signal_name(sig),
                        args.out.display()
                    );
                    lock.remove();
                    std::process::exit(
                        crate::EXIT_INTERRUPTED_BASE + i32::try_from(sig).unwrap_or(0),
                    );
                }
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
        });
        let written = pool.install(|| {
            // Added up as one result: the first failed write (a full disk) stops the run.
            todo()
                .par_bridge()
                .try_fold(Tally::default, |mut tally, x| {
                    let x = x?;
                    let line = run_one(
                        &m.scenario,
                        &terrains[x.terrain],
                        &m.terrains[x.terrain],
                        &x,
                        args.montecarlo,
                    );
                    let mut text = serde_json::to_string(&line)
                        .map_err(|e| crate::Internal(format!("cannot encode a result: {e}")))?;
                    text.push('\n');
                    let mut f = file
                        .lock()
                        .map_err(|_| crate::Internal("a writer thread failed".to_owned()))?;
                    write_line(&mut f, text.as_bytes()).map_err(io)?;
                    bar.inc(1);
                    tally.add(&line);
                    Ok::<_, anyhow::Error>(tally)
                })
                .try_reduce(Tally::default, |a, b| Ok(a.merged(b)))
        });
        finished.store(true, Ordering::SeqCst);
        written
    });
    bar.finish_and_clear();
    drop(signals);
    let tally = done.merged(written?);
    crate::print_out(&summary(&tally))?;
    crate::write_output(&args.out.with_extension("svg"), summary_svg(&tally).as_bytes())?;
    Ok(ExitCode::SUCCESS)
}

/// Writes one line whole, or not at all: a write that fails part-way (a full disk, a file size
/// limit) is cut back, so the file ends with the last whole line.
fn write_line(f: &mut std::fs::File, text: &[u8]) -> std::io::Result<()> {
    let before = f.metadata()?.len();
    let result = f.write_all(text).and_then(|()| f.flush());
    if result.is_err() {
        let _ = f.set_len(before);
    }
    result
}

fn distance(l: &Line) -> f64 {
    (l.goal[0] - l.start[0]).hypot(l.goal[1] - l.start[1])
}

/// The slowest missions a summary names.
const SLOWEST: usize = 5;

/// What a batch's summary says, added up one line at a time: it does not grow with the batch
/// (a batch of 10^6 missions holds no line once it is written).
#[derive(Debug, Default)]
pub(crate) struct Tally {
    /// Lines by status.
    statuses: BTreeMap<String, usize>,
    /// 25 m distance bands: (band start, feasible, total).
    bands: BTreeMap<u64, (usize, usize)>,
    /// Missions by hop count.
    hops: BTreeMap<usize, usize>,
    /// The slowest, slowest first (ties by id): (time, id, status).
    slowest: Vec<(f64, String, String)>,
}

impl Tally {
    pub(crate) fn add(&mut self, l: &Line) {
        *self.statuses.entry(l.status.clone()).or_default() += 1;
        let band = self.bands.entry((distance(l) / 25.0).floor() as u64 * 25).or_default();
        band.1 += 1;
        if l.status == "feasible" {
            band.0 += 1;
        }
        if let Some(n) = l.hop_count {
            *self.hops.entry(n).or_default() += 1;
        }
        self.slowest.push((l.time_s, l.id.clone(), l.status.clone()));
        self.keep_slowest();
    }

    /// Both tallies in one; the same whatever the order they were added in.
    pub(crate) fn merged(mut self, other: Self) -> Self {
        for (status, n) in other.statuses {
            *self.statuses.entry(status).or_default() += n;
        }
        for (band, (ok, n)) in other.bands {
            let b = self.bands.entry(band).or_default();
            (b.0, b.1) = (b.0 + ok, b.1 + n);
        }
        for (h, n) in other.hops {
            *self.hops.entry(h).or_default() += n;
        }
        self.slowest.extend(other.slowest);
        self.keep_slowest();
        self
    }

    fn keep_slowest(&mut self) {
        self.slowest.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        self.slowest.truncate(SLOWEST);
    }

    fn count(&self, status: &str) -> usize {
        self.statuses.get(status).copied().unwrap_or(0)
    }
}

pub(crate) fn summary(t: &Tally) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} missions: {} feasible, {} infeasible, {} errors",
        t.statuses.values().sum::<usize>(),
        t.count("feasible"),
        t.count("infeasible"),
        t.count("error")
    );
    let _ = writeln!(out, "feasibility by distance:");
    for (band, (ok, n)) in &t.bands {
        let _ = writeln!(
            out,
            "  {band:>5}-{:<5} m  {:>5.1} % of {n}",
            band + 25,
            100.0 * *ok as f64 / *n as f64
        );
    }
    let _ = writeln!(out, "hops:");
    for (h, n) in &t.hops {
        let _ = writeln!(out, "  {h:>3} hops  {n}");
    }
    let _ = writeln!(out, "slowest:");
    for (time_s, id, status) in &t.slowest {
        let _ = writeln!(out, "  {id} {time_s:.3} s ({status})");
    }
    out
}

/// Bars: feasibility rate per distance band (left), hop-count histogram (right).
pub(crate) fn summary_svg(t: &Tally) -> String {
    let bands: Vec<saltus_figures::DistanceBand> = t
        .bands
        .iter()
        .map(|(&from_m, &(feasible, missions))| saltus_figures::DistanceBand {
            from_m,
            feasible,
            missions,
        })
        .collect();
    let hops: Vec<(usize, usize)> = t.hops.iter().map(|(&h, &n)| (h, n)).collect();
    saltus_figures::batch_summary(&bands, &hops)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(id: &str, distance_m: f64, status: &str, hops: Option<usize>, time_s: f64) -> Line {
        Line {
            id: id.to_owned(),
            terrain: "t".to_owned(),
            start: [0.0; 3],
            goal: [distance_m, 0.0, 0.0],
            status: status.to_owned(),
            hop_count: hops,
            total_takeoff_speed: None,
            points_per_segment: None,
            time_s,
            reason: None,
            montecarlo: None,
        }
    }

    #[test]
    fn a_tally_is_the_same_whatever_the_order_and_keeps_only_the_slowest() {
        let lines: Vec<Line> = (0..40)
            .map(|i| {
                let feasible = i % 3 != 0;
                line(
                    &format!("m-{i}"),
                    f64::from(i) * 4.0,
                    if feasible { "feasible" } else { "infeasible" },
                    feasible.then_some(1 + i as usize % 4),
                    // Ties in time: the ids decide.
                    f64::from(i % 7),
                )
            })
            .collect();
        let mut one = Tally::default();
        for l in &lines {
            one.add(l);
        }
        // In two parts added in the other order, as the threads of a batch do.
        let (mut a, mut b) = (Tally::default(), Tally::default());
        for l in lines.iter().rev() {
            if l.id.len() % 2 == 0 { &mut a } else { &mut b }.add(l);
        }
        let two = b.merged(a);
        assert_eq!(summary(&one), summary(&two));
        assert_eq!(summary_svg(&one), summary_svg(&two));
        assert_eq!(one.slowest.len(), SLOWEST);
        let slow: Vec<&str> = one.slowest.iter().map(|s| s.1.as_str()).collect();
        assert_eq!(slow, ["m-13", "m-20", "m-27", "m-34", "m-6"]);
        let text = summary(&one);
        assert!(text.starts_with("40 missions: 26 feasible, 14 infeasible, 0 errors"), "{text}");
        // 0-25 m: i = 0..=6, of which 0, 3 and 6 infeasible.
        assert!(text.contains("    0-25    m   57.1 % of 7"), "{text}");
    }
}
