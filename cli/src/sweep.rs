//! `quadlab sweep`: a grid or Monte-Carlo set of runs of one scenario, on
//! every core (rayon), one summary CSV row per run (see
//! `quadlab_lab::sweep`). Rows come out in run order whatever the number of
//! threads, and each run depends only on the plan and its index, so
//! `--jobs 1`, all cores and the union of `--shard I/N` slices give the same
//! bytes.

use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{Context, Result, anyhow};
use quadlab_lab::sweep::{Plan, parse_shard, row, shard_range};
use rayon::prelude::*;

/// What `quadlab sweep` was asked to do.
pub struct SweepArgs<'a> {
    /// The scenario file.
    pub scenario: &'a Path,
    /// `--set KEY=SPEC` (grid) arguments.
    pub sets: &'a [String],
    /// `--random KEY=DIST` arguments.
    pub randoms: &'a [String],
    /// Runs per grid point (`--runs`).
    pub runs: u64,
    /// Seed of the draws (`--seed`).
    pub seed: u64,
    /// Worker threads (`--jobs`); `None`: one per core.
    pub jobs: Option<usize>,
    /// `--shard I/N`.
    pub shard: Option<&'a str>,
}

/// Runs per thread submitted to the pool at a time: rows are written in
/// order after each chunk, so memory stays bounded for any sweep size.
const CHUNK_PER_THREAD: u64 = 256;

/// Runs the sweep, writing the header and one row per run to `out`, and a
/// progress line to stderr for a sweep longer than a few seconds.
pub fn sweep(args: &SweepArgs, out: &mut dyn Write) -> Result<()> {
    let text = quadlab_lab::read(args.scenario)?;
    let name = args.scenario.display().to_string();
    let plan = Plan::new(&name, &text, args.sets, args.randoms, args.runs, args.seed)?;
    let (lo, hi) = match args.shard {
        Some(s) => {
            let (i, n) = parse_shard(s)?;
            shard_range(plan.len(), i, n)?
        }
        None => (0, plan.len()),
    };
    let jobs = match args.jobs {
        Some(0) => return Err(anyhow!("--jobs: must be at least 1")),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("starting the worker threads")?;
    writeln!(out, "{}", plan.header())?;
    let done = AtomicU64::new(0);
    let mut progress = crate::Progress::new(hi - lo, "sweep run");
    let mut start = lo;
    while start < hi {
        let end = hi.min(start + CHUNK_PER_THREAD * jobs as u64);
        let rows: Vec<String> = pool.install(|| {
            (start..end)
                .into_par_iter()
                .map(|i| {
                    let r = row(&plan.run(i));
                    done.fetch_add(1, Ordering::Relaxed);
                    r
                })
                .collect()
        });
        for r in rows {
            writeln!(out, "{r}")?;
        }
        progress.report(done.load(Ordering::Relaxed));
        start = end;
    }
    out.flush().context("writing output")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::ffi::OsString;
    use std::path::PathBuf;

    /// `quadlab tune --write` of fig8: with every gain given, no run tunes.
    const GAINS: &str = "
[controller.roll]
kp = 0.0667649659278079
ki = 0.04005897955668474
kd = 0.027038595124926484
tf = 0.016666666666666666
[controller.pitch]
kp = 0.0667649659278079
ki = 0.04005897955668474
kd = 0.027038595124926484
tf = 0.016666666666666666
[controller.yaw]
kp = 0.03133940062334153
ki = 0.009401820187002459
kd = 0.024346815740833593
tf = 0.03333333333333333
[controller.altitude]
kp = 2.351241794269118
ki = 0.7053725382807354
kd = 1.1947580355516445
tf = 0.03333333333333333
";

    fn scenario() -> PathBuf {
        // fig8 at 1 s with its tuned gains, so the tests run quickly.
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
        let text = std::fs::read_to_string(root.join("examples/scenarios/fig8-roll-step.toml"))
            .unwrap()
            .replace("duration = 5.0", "duration = 1.0")
            + GAINS;
        let dir = std::env::temp_dir().join(format!("quadlab-sweep-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // A file per call: the tests run in parallel, and one test reading
        // the file while another rewrote it failed with a parse error
        // (seen once in a CI run on 2026-12-24).
        static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let path = dir.join(format!("fig8-short-{n}.toml"));
        std::fs::write(&path, text).unwrap();
        path
    }

    fn sweep(extra: &[&str]) -> String {
        let path = scenario();
        let mut args: Vec<OsString> = vec!["sweep".into(), path.into()];
        args.extend(extra.iter().map(OsString::from));
        let mut out = Vec::new();
        crate::run(args, &mut out).unwrap();
        String::from_utf8(out).unwrap()
    }

    const MC: [&str; 6] = [
        "--random",
        "vehicle.mass=normal(0.468,0.02)",
        "--runs",
        "12",
        "--seed",
        "7",
    ];

    #[test]
    fn one_thread_and_many_give_the_same_bytes_and_shards_union_is_the_whole() {
        let one = sweep(&[&MC[..], &["--jobs", "1"]].concat());
        let many = sweep(&[&MC[..], &["--jobs", "4"]].concat());
        assert_eq!(one, many);
        let lines: Vec<&str> = one.lines().collect();
        assert_eq!(lines.len(), 1 + 12, "{one}");
        assert_eq!(
            lines[0],
            "run,vehicle.mass,status,overshoot_pct,settling_time_s,rise_time_s,final_error_pct,end_s,message"
        );
        // Every run flew, and the draws differ from run to run.
        assert!(lines[1..].iter().all(|l| l.contains(",ok,")), "{one}");
        let masses: std::collections::BTreeSet<&str> = lines[1..]
            .iter()
            .map(|l| l.split(',').nth(1).unwrap())
            .collect();
        assert_eq!(masses.len(), 12);
        let mut union = vec![lines[0].to_string()];
        for i in 1..=5 {
            let shard = format!("{i}/5");
            let part = sweep(&[&MC[..], &["--shard", &shard]].concat());
            let mut rows = part.lines();
            assert_eq!(rows.next(), Some(lines[0]));
            union.extend(rows.map(String::from));
        }
        assert_eq!(union.join("\n") + "\n", one);
        // Another seed, other draws.
        let other = sweep(&[&MC[..4], &["--seed", "8"]].concat());
        assert_ne!(other, one);
    }

    #[test]
    fn a_grid_writes_one_row_per_point() {
        let out = sweep(&["--set", "controller.roll.kp=0.04:0.08:0.005"]);
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines.len(), 1 + 9, "{out}");
        assert!(lines[0].starts_with("run,controller.roll.kp,status,"));
        assert!(lines[1].starts_with("0,0.04,ok,"), "{}", lines[1]);
        assert!(lines[9].starts_with("8,0.08,ok,"), "{}", lines[9]);
        // The gain changes the response: the final error really varies.
        let err: Vec<f64> = lines[1..]
            .iter()
            .map(|l| l.split(',').nth(6).unwrap().parse().unwrap())
            .collect();
        assert!(err.iter().any(|e| *e != err[0]), "{err:?}");
    }

    #[test]
    fn bad_arguments_are_one_line_errors() {
        let path = scenario();
        let err = |extra: &[&str]| {
            let mut args: Vec<OsString> = vec!["sweep".into(), path.clone().into()];
            args.extend(extra.iter().map(OsString::from));
            crate::run(args, &mut Vec::new()).unwrap_err().to_string()
        };
        assert!(err(&["--set", "vehicle.mass=1", "--jobs", "0"]).contains("--jobs"));
        assert!(err(&["--set", "vehicle.mass=1", "--shard", "3/2"]).contains("--shard"));
        assert!(err(&["--random", "vehicle.mass=normal(1,0)"]).contains("sd: must be > 0"));
        assert!(err(&[]).contains("nothing to vary"));
    }
}
