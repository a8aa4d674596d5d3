//! `saltus batch MANIFEST.toml --out RESULTS.jsonl [--jobs N] [--shard I/N] [--resume]
//! [--montecarlo RUNS] [--corridors]`: the
//! arguments, what it says on stderr, its progress bar, the output's lock and the signals that
//! stop it. The batch itself (shards, missions, lines, resuming, the record beside the output,
//! the summary) is `saltus-batch`; the merge of its shards is `merge.rs`.

use std::io::IsTerminal as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context as _;
use saltus_batch::{
    Batch, LoadRule, Output, Shard, agree_on_record, done, resume_command, summary,
};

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
    /// montecarlo table otherwise), adding `montecarlo` to its line.
    #[arg(long, value_name = "RUNS")]
    montecarlo: Option<usize>,
    /// Read every GeoTIFF of the manifest by its missions' corridors, not only those over
    /// the whole-read limit (2^28 samples): memory bounded by the corridors in flight.
    #[arg(long)]
    corridors: bool,
}

/// Runs `saltus batch`.
pub fn run(args: &BatchArgs) -> anyhow::Result<ExitCode> {
    let batch = load(args)?;
    let total = batch.missions().len();
    let shard = Shard::from_env(args.shard.as_deref())?;
    if let Some(dir) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        crate::create_output_dir(dir)?;
    }
    // Before the output is read: a second run on it stops here, naming the first.
    let lock = saltus_batch::OutputLock::take(
        &args.out,
        "wait for it to finish, or stop it and run this batch again with --resume",
    )?;
    if let Some(sh) = shard {
        agree_on_record(&args.manifest, &args.out, sh, total)?;
    }
    // What the output holds already: its ids and their part of the summary.
    let before = done(&args.out, args.resume)?;
    // This shard's missions still to run, made again as they are run (Batch::load drew each
    // once already: a draw cannot fail here).
    let to_run = batch.todo(shard, &before.ids).count();
    let resume = announce(args, shard, total, to_run);
    let output = Output::open(&args.out, &before)?;
    let bar = crate::progress_bar(
        to_run as u64,
        "{bar:40} {pos}/{len} missions, {per_sec}, ETA {eta}",
        std::io::stderr().is_terminal(),
    );
    let threads = args.jobs.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the threads")?;
    let signals = crate::guard::Signals::catch()?;
    let finished = AtomicBool::new(false);
    let written = std::thread::scope(|scope| {
        // On SIGINT or SIGTERM: wait for the line being written, then stop with every finished
        // line whole in the file and the missions in flight dropped.
        scope.spawn(|| {
            while !finished.load(Ordering::SeqCst) {
                if let Some(sig) = signals.caught() {
                    let _writing = output.hold();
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
            batch.run(batch.todo(shard, &before.ids), args.montecarlo, &output, &|| bar.inc(1))
        });
        finished.store(true, Ordering::SeqCst);
        written
    });
    bar.finish_and_clear();
    drop(signals);
    let tally = before.tally.merged(written?);
    crate::print_out(&summary(&tally))?;
    crate::write_output(
        &args.out.with_extension("svg"),
        saltus_batch::summary_svg(&tally).as_bytes(),
    )?;
    Ok(ExitCode::SUCCESS)
}

/// The batch of the manifest, read as `--corridors` says.
fn load(args: &BatchArgs) -> anyhow::Result<Batch> {
    let rule =
        if args.corridors { LoadRule { corridor_above_samples: 0 } } else { LoadRule::default() };
    Ok(Batch::load_with(&args.manifest, &rule)?)
}

/// Says on stderr what this run does (`shard` of the `total` missions, `to_run` of them still
/// to run) and how to resume it; that command.
fn announce(args: &BatchArgs, shard: Option<Shard>, total: usize, to_run: usize) -> String {
    let mine = shard.map_or(total, |s| s.size(total));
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
    let resume = resume_command(
        &args.manifest,
        &args.out,
        shard.map(|s| (s.index, s.count)),
        args.montecarlo,
    );
    eprintln!(
        "saltus: {what}: {} of its {} missions, {} already in {}, {} to run\n\
         saltus: to resume this run: {resume}",
        mine,
        total,
        mine - to_run,
        args.out.display(),
        to_run,
    );
    resume
}
