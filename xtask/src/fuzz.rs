//! `cargo xtask fuzz [--minutes N] [--seed S]`: the fuzz suite
//! (`docs/untrusted-input.md`) run for longer than the replay `cargo xtask
//! test` does, optimised, on fresh random inputs. The targets are the
//! suite's tests themselves: they read `QUADLAB_FUZZ_SECONDS` (time per
//! target), `QUADLAB_FUZZ_SEED` and `QUADLAB_FUZZ_SAVE` (failing inputs go
//! to `target/fuzz-failures/TARGET/`). The link-protocol fuzz in
//! `core/tests/it/fuzz.rs` has a fixed size, so it is repeated with a new
//! seed until its share of the time is used.

use std::process::Command;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result, bail};

use crate::test::run;

/// The targets: the cargo arguments that run each, after `cargo test
/// --release`. The last one is core's fixed-size protocol fuzz.
const TARGETS: &[(&str, &[&str])] = &[
    (
        "scenario",
        &[
            "-p",
            "quadlab-fuzz",
            "--test",
            "targets",
            "fuzz_scenario_parser",
        ],
    ),
    (
        "run CSV",
        &[
            "-p",
            "quadlab-fuzz",
            "--test",
            "targets",
            "fuzz_run_csv_reader",
        ],
    ),
    (
        "thrust CSV",
        &[
            "-p",
            "quadlab-fuzz",
            "--test",
            "targets",
            "fuzz_thrust_csv_reader",
        ],
    ),
    (
        "URL state",
        &["-p", "quadlab-fuzz", "--test", "targets", "fuzz_url_state"],
    ),
    (
        "imported progress",
        &[
            "-p",
            "quadlab-fuzz",
            "--test",
            "targets",
            "fuzz_imported_progress",
        ],
    ),
    (
        "lesson render",
        &[
            "-p",
            "quadlab-lab",
            "--lib",
            "fuzz_lesson_corpus_replays_safely",
        ],
    ),
];

/// Core's protocol fuzz (1.05 M inputs a run).
const PROTOCOL: &[&str] = &["-p", "quadlab-core", "--test", "it", "fuzz_"];

/// Entry point of `cargo xtask fuzz`.
pub fn main(args: &[String]) -> Result<()> {
    let mut minutes = 10.0_f64;
    let mut seed = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(1, |d| d.as_secs());
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let value = it.next().with_context(|| format!("{a} needs a value"))?;
        match a.as_str() {
            "--minutes" => {
                minutes = value
                    .parse()
                    .with_context(|| format!("--minutes {value}"))?
            }
            "--seed" => seed = value.parse().with_context(|| format!("--seed {value}"))?,
            _ => bail!("unknown option {a} (cargo xtask fuzz [--minutes N] [--seed S])"),
        }
    }
    if !(minutes.is_finite() && minutes > 0.0 && minutes <= 24.0 * 60.0) {
        bail!("--minutes must be in (0, 1440], got {minutes}");
    }
    // Build everything first, so build time is not fuzz time.
    let mut build = cargo_test(&[
        "-p",
        "quadlab-fuzz",
        "-p",
        "quadlab-lab",
        "-p",
        "quadlab-core",
        "--no-run",
    ]);
    run(&mut build)?;
    let share = Duration::from_secs_f64(minutes * 60.0 / (TARGETS.len() + 1) as f64);
    println!(
        "xtask fuzz: {minutes} min, seed {seed}, {:.0} s per target; failing inputs go to target/fuzz-failures/",
        share.as_secs_f64()
    );
    for (i, (name, target)) in TARGETS.iter().enumerate() {
        println!("\n==> fuzz {name}");
        let mut cmd = cargo_test(target);
        cmd.args(["--", "--nocapture", "--test-threads=1"])
            .env("QUADLAB_FUZZ_SECONDS", share.as_secs_f64().to_string())
            .env(
                "QUADLAB_FUZZ_SEED",
                (seed.wrapping_add(i as u64)).to_string(),
            )
            .env("QUADLAB_FUZZ_SAVE", "1");
        run(&mut cmd)?;
    }
    println!("\n==> fuzz link protocol (core/tests/it/fuzz.rs, repeated with new seeds)");
    let start = Instant::now();
    let mut runs = 0u64;
    while runs == 0 || start.elapsed() < share {
        let mut cmd = cargo_test(PROTOCOL);
        cmd.args(["--", "--nocapture"]).env(
            "QUADLAB_FUZZ_SEED",
            seed.wrapping_add(1000 + runs).to_string(),
        );
        run(&mut cmd)?;
        runs += 1;
    }
    println!("\nxtask fuzz: every target clean (protocol: {runs} runs of 1.05 M inputs)");
    Ok(())
}

fn cargo_test(args: &[&str]) -> Command {
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.args(["test", "--release", "-q"]).args(args);
    cmd
}
