//! A seeded mutation fuzzer, the engine of QuadLab's fuzz suite
//! (`docs/untrusted-input.md`). It has no dependencies, so every crate's
//! tests can use it: a target is a function from bytes to `Result<(), String>`
//! (`Err` = an invariant broke), run on every seed of a corpus folder and on
//! mutations of them (bit flips, byte edits, cuts, splices of seeds and of a
//! per-target dictionary of hostile tokens), each input with a time bound
//! and caught panics.
//!
//! The budget is [`Budget::from_env`]: by default a fixed number of
//! mutations (the replay `cargo test` runs, well under a minute for the whole
//! suite); `QUADLAB_FUZZ_SECONDS=N` runs each target for N seconds instead,
//! with a seed from `QUADLAB_FUZZ_SEED` (what `cargo xtask fuzz --minutes N`
//! sets).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The longest a mutated input may grow \[bytes\] (seeds may be longer): it
/// bounds the memory one input takes.
pub const MAX_INPUT_BYTES: usize = 256 * 1024;

/// The per-input time bound: an input that takes longer is a failure (a
/// hang; the were runs of 20 s to 40 min). Generous, since the
/// replay runs unoptimised on shared 2-core machines (slowest measured:
/// 2.1 s, a 256 KiB thrust CSV fitted three times, at load 21); the slowest
/// input of a run is reported so the margin shows.
pub const MAX_INPUT_TIME: Duration = Duration::from_secs(10);

/// The peak resident memory a fuzz test process may reach \[bytes\]
/// (512 MiB; measured: 86 MiB for the five targets of `fuzz/tests`
/// running in parallel, inputs at most [`MAX_INPUT_BYTES`]).
pub const MAX_PEAK_MEMORY_BYTES: u64 = 512 << 20;

/// How long a target runs.
#[derive(Clone, Copy, Debug)]
pub enum Budget {
    /// The seeds, then this many mutations (a fixed, seeded replay).
    Inputs(u64),
    /// The seeds, then mutations until this much time has passed.
    Time(Duration),
}

impl Budget {
    /// `QUADLAB_FUZZ_SECONDS` seconds per target if set, else
    /// `Budget::Inputs(default_inputs)`.
    pub fn from_env(default_inputs: u64) -> Budget {
        match std::env::var("QUADLAB_FUZZ_SECONDS")
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
        {
            Some(s) if s.is_finite() && s > 0.0 => Budget::Time(Duration::from_secs_f64(s)),
            _ => Budget::Inputs(default_inputs),
        }
    }
}

/// A small seeded generator (xorshift64*), so a replay is the same every run.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed` (0 is replaced by a fixed odd constant).
    pub fn new(seed: u64) -> Rng {
        Rng(if seed == 0 {
            0x9E37_79B9_7F4A_7C15
        } else {
            seed
        })
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// A number in `0..n` (`n` > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
}

/// One target: its name, its seeds and dictionary, and the check.
pub struct Target<'a> {
    /// Shown in reports; also the corpus folder's name.
    pub name: &'a str,
    /// The seeds.
    pub seeds: Vec<Vec<u8>>,
    /// Hostile tokens spliced into inputs.
    pub dictionary: &'a [&'a [u8]],
    /// The check: `Err` names the broken invariant.
    pub check: &'a dyn Fn(&[u8]) -> Result<(), String>,
}

/// What a run did.
#[derive(Debug)]
pub struct Report {
    /// Inputs run (seeds and mutations).
    pub inputs: u64,
    /// The slowest input's time.
    pub slowest: Duration,
    /// Failures: the input (cut to 200 bytes, lossy) and what broke.
    pub failures: Vec<(String, String)>,
}

/// Mutates `input` in place: 1–4 edits drawn from bit flips, random or
/// dictionary bytes, deletions, duplications, cuts and splices of another
/// seed, then cut to [`MAX_INPUT_BYTES`].
pub fn mutate(rng: &mut Rng, input: &mut Vec<u8>, seeds: &[Vec<u8>], dictionary: &[&[u8]]) {
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(input.len() + 1);
        match rng.below(8) {
            0 if !input.is_empty() => {
                let i = at.min(input.len() - 1);
                input[i] ^= 1 << rng.below(8);
            }
            1 if !input.is_empty() => {
                let i = at.min(input.len() - 1);
                input[i] = rng.next_u64() as u8;
            }
            2 if !dictionary.is_empty() => {
                let token = dictionary[rng.below(dictionary.len())];
                input.splice(at..at, token.iter().copied());
            }
            3 => {
                let end = (at + 1 + rng.below(16)).min(input.len());
                input.drain(at.min(end)..end);
            }
            4 => {
                // Repeat a slice many times: long values, deep nesting.
                let end = (at + 1 + rng.below(8)).min(input.len());
                let piece = input[at.min(end)..end].to_vec();
                let most = if rng.below(4) == 0 { 5000 } else { 8 };
                let times = 1 + rng.below(most);
                for _ in 0..times {
                    input.splice(at..at, piece.iter().copied());
                    if input.len() > MAX_INPUT_BYTES {
                        break;
                    }
                }
            }
            5 if !seeds.is_empty() => {
                let other = &seeds[rng.below(seeds.len())];
                let from = rng.below(other.len() + 1);
                let end = (from + rng.below(256)).min(other.len());
                input.splice(at..at, other[from..end].iter().copied());
            }
            6 => input.truncate(at),
            _ => {
                let b = [
                    b'\n', b'"', b'[', b']', b'{', b'}', b'=', b',', b'\\', b'#', 0, 0xff,
                ];
                input.insert(at, b[rng.below(b.len())]);
            }
        }
    }
    input.truncate(MAX_INPUT_BYTES);
}

/// Runs `target` within `budget` from `seed`: every seed once, then
/// mutations. A panic, an `Err` or an input slower than [`MAX_INPUT_TIME`]
/// is a failure; with `QUADLAB_FUZZ_SAVE` set, each failing input is saved
/// in `target/fuzz-failures/NAME/` to replay.
pub fn run(target: &Target, budget: Budget, seed: u64) -> Report {
    let mut rng = Rng::new(seed);
    let mut report = Report {
        inputs: 0,
        slowest: Duration::ZERO,
        failures: Vec::new(),
    };
    let start = Instant::now();
    let one = |input: &[u8], report: &mut Report| {
        let t0 = Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(|| (target.check)(input)));
        let took = t0.elapsed();
        report.inputs += 1;
        report.slowest = report.slowest.max(took);
        let failure = match outcome {
            Ok(Ok(())) if took <= MAX_INPUT_TIME => None,
            Ok(Ok(())) => Some(format!("took {took:?}, above the bound {MAX_INPUT_TIME:?}")),
            Ok(Err(why)) => Some(why),
            Err(_) => Some("panicked".to_string()),
        };
        if let Some(why) = failure {
            save_failure(target.name, input);
            let shown = String::from_utf8_lossy(&input[..input.len().min(200)]).into_owned();
            report.failures.push((shown, why));
        }
    };
    for s in &target.seeds {
        one(s, &mut report);
    }
    if target.seeds.is_empty() {
        return report;
    }
    let mut n = 0u64;
    loop {
        let done = match budget {
            Budget::Inputs(max) => n >= max,
            Budget::Time(d) => start.elapsed() >= d,
        };
        if done || report.failures.len() >= 20 {
            break;
        }
        let mut input = target.seeds[rng.below(target.seeds.len())].clone();
        mutate(&mut rng, &mut input, &target.seeds, target.dictionary);
        one(&input, &mut report);
        n += 1;
    }
    report
}

fn save_failure(name: &str, input: &[u8]) {
    if std::env::var_os("QUADLAB_FUZZ_SAVE").is_none() {
        return;
    }
    let dir = workspace_root().join("target/fuzz-failures").join(name);
    let hash = input.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x100_0000_01b3)
    });
    if std::fs::create_dir_all(&dir).is_ok() {
        let _ = std::fs::write(dir.join(format!("{hash:016x}")), input);
    }
}

/// The workspace root (the parent of `fuzz/`).
pub fn workspace_root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().map(PathBuf::from).unwrap_or(manifest)
}

/// Every file in `dir` (not recursive), sorted by name, as seeds; a missing
/// folder gives none.
pub fn seeds_in(dir: &Path) -> Vec<Vec<u8>> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    paths.sort();
    paths.iter().filter_map(|p| std::fs::read(p).ok()).collect()
}

/// The run's seed: `QUADLAB_FUZZ_SEED` if set, else `default`.
pub fn seed_from_env(default: u64) -> u64 {
    std::env::var("QUADLAB_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// The peak resident memory of this process \[bytes\] (Linux `VmHWM`), if
/// known.
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Panics with the failures of `report` (for tests), or if the process's
/// peak memory passed [`MAX_PEAK_MEMORY_BYTES`]; else prints one line.
#[track_caller]
pub fn assert_clean(name: &str, report: &Report) {
    let peak = peak_memory_bytes().unwrap_or(0);
    println!(
        "fuzz {name}: {} inputs, slowest {:?}, peak memory {} MiB",
        report.inputs,
        report.slowest,
        peak >> 20
    );
    assert!(
        peak <= MAX_PEAK_MEMORY_BYTES,
        "fuzz {name}: peak memory {} MiB, above {} MiB",
        peak >> 20,
        MAX_PEAK_MEMORY_BYTES >> 20
    );
    assert!(
        report.failures.is_empty(),
        "fuzz {name}: {} failures, first: {:?}",
        report.failures.len(),
        report.failures.first()
    );
}
