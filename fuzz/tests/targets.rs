//! The fuzz targets of the lab's untrusted inputs (issue 14,
//! `docs/untrusted-input.md`): scenario files, CSVs (the run CSV `identify`
//! reads and the thrust-stand CSV), the simulator's URL state and imported
//! lesson progress. Each replays its checked-in corpus (`fuzz/corpus/NAME/`,
//! plus the shipped examples) and a fixed number of seeded mutations in
//! `cargo test`; `cargo xtask fuzz --minutes N` runs each for longer. The
//! lesson renderer's target lives beside its allow-list
//! (`lab/src/lessons/hostile_tests.rs`) and the link protocol's in
//! `core/tests/it/fuzz.rs`.
//!
//! Every target checks: no panic, each input within the time bound, and an
//! error that is one line of bounded length.

use quadlab_fuzz::{Budget, Target, assert_clean, run, seed_from_env, seeds_in, workspace_root};
use quadlab_lab::scenario::{Scenario, Source};
use quadlab_lab::setup::Setup;
use quadlab_lessons::progress::Progress;

/// Mutations per target in the default replay.
const REPLAY_INPUTS: u64 = 3000;

/// The longest error message a target may print \[bytes\]: 400 chars of
/// message (`quadlab_lab::error::MAX_MESSAGE_CHARS`, up to 4 bytes each)
/// with a key and a file name.
const MAX_ERROR_BYTES: usize = 2200;

/// An error shown to a user: one line, bounded.
fn shown(what: &str, message: &str) -> Result<(), String> {
    if message.contains(['\n', '\r']) {
        return Err(format!("{what}: not one line: {message:?}"));
    }
    if message.len() > MAX_ERROR_BYTES {
        return Err(format!(
            "{what}: {} bytes, above {MAX_ERROR_BYTES}: {:?}…",
            message.len(),
            message.chars().take(120).collect::<String>()
        ));
    }
    if message.trim().is_empty() {
        return Err(format!("{what}: empty message"));
    }
    Ok(())
}

fn corpus(name: &str) -> Vec<Vec<u8>> {
    seeds_in(&workspace_root().join("fuzz/corpus").join(name))
}

fn budget() -> Budget {
    Budget::from_env(REPLAY_INPUTS)
}

fn scenario(bytes: &[u8]) -> Result<(), String> {
    let text = String::from_utf8_lossy(bytes);
    match Scenario::parse(&Source {
        name: "fuzz.toml",
        text: &text,
    }) {
        Ok(_) => Ok(()),
        Err(e) => shown("scenario error", &e.to_string()),
    }
}

const SCENARIO_DICT: &[&[u8]] = &[
    b"[controller]\n",
    b"[controller]   # c\n",
    b"[controller.roll]\nki = 1\n",
    b"[[inputs]]\nt = 0\nrotor_speeds = [1, 1, 1, 1]\n",
    b"[actuator]\nthrust_csv = \"/dev/zero\"\n",
    b"[[disturbance]]\nkind = \"random\"\n",
    b"[reference.square_wave]\ntarget = \"motors\"\namplitude = 1\n",
    b"1e308",
    b"-1e308",
    b"nan",
    b"inf",
    b"1e-9",
    b"\"\"\"a\nb\"\"\"",
    b"[1, 2, 3, 4, 5]",
    b"{ a = 1 }",
    b"period = 0.5\n",
    b"roll_crossover = 1e-9\n",
    b"link_loss_at = 1e308\n",
    b"duration = 1e6\n",
    b"dt = 1e-9\n",
    b"model = \"rig-single-axis\"\n",
    b"\xff\xfe",
];

#[test]
fn fuzz_scenario_parser() {
    let mut seeds = corpus("scenario");
    seeds.extend(seeds_in(&workspace_root().join("examples/scenarios")));
    let target = Target {
        name: "scenario",
        seeds,
        dictionary: SCENARIO_DICT,
        check: &scenario,
    };
    assert_clean("scenario", &run(&target, budget(), seed_from_env(1)));
}

fn run_csv(bytes: &[u8]) -> Result<(), String> {
    use quadlab_lab::csv::{columns, even_time_step};
    let text = String::from_utf8_lossy(bytes);
    match columns("fuzz.csv", &text, &["t", "u3-u1", "phi"]) {
        Ok(c) if c.values[0].len() >= 2 => {
            if let Err(e) = even_time_step("fuzz.csv", &c.values[0], &c.lines) {
                shown("csv time error", &e.to_string())?;
            }
            if c.values.iter().flatten().any(|v| !v.is_finite()) {
                return Err("a non-finite value passed".to_string());
            }
            Ok(())
        }
        Ok(_) => Ok(()),
        Err(e) => shown("csv error", &e.to_string()),
    }
}

fn thrust_csv(bytes: &[u8]) -> Result<(), String> {
    use quadlab_core::model::actuator::ThrustCurve;
    let text = String::from_utf8_lossy(bytes);
    for degree in [1, 2, 3] {
        match ThrustCurve::fit_csv(&text, degree) {
            Ok(fit) => {
                let c = fit.curve;
                for u in [0.0, 50.0, 100.0] {
                    let t = c.thrust_n(u);
                    if !(t.is_finite() && t >= 0.0) {
                        return Err(format!("thrust {t} N at {u} %"));
                    }
                    let back = c.command_for_thrust(t);
                    if !back.is_finite() {
                        return Err(format!("command {back} for {t} N"));
                    }
                }
            }
            Err(e) => shown("thrust fit error", &e.to_string())?,
        }
    }
    Ok(())
}

const CSV_DICT: &[&[u8]] = &[
    b"nan",
    b"inf",
    b"-inf",
    b"1e308",
    b"1e999",
    b",",
    b",,",
    b"\n",
    b"\r\n",
    b"#",
    b"t,u3,u1,phi\n",
    b"0x10",
    b"1_000",
    b"+1",
    b"-0",
    b"\xff",
];

#[test]
fn fuzz_run_csv_reader() {
    let target = Target {
        name: "run-csv",
        seeds: corpus("run-csv"),
        dictionary: CSV_DICT,
        check: &run_csv,
    };
    assert_clean("run-csv", &run(&target, budget(), seed_from_env(2)));
}

#[test]
fn fuzz_thrust_csv_reader() {
    let target = Target {
        name: "thrust-csv",
        seeds: corpus("thrust-csv"),
        dictionary: CSV_DICT,
        check: &thrust_csv,
    };
    assert_clean("thrust-csv", &run(&target, budget(), seed_from_env(3)));
}

fn url_state(bytes: &[u8]) -> Result<(), String> {
    let query = String::from_utf8_lossy(bytes);
    let (setup, rejected) = Setup::from_query(&query);
    for r in &rejected {
        shown("URL state message", r)?;
    }
    // What the page writes back to the address is a link it reads again
    // unchanged.
    let again = setup.to_query();
    let (setup2, rejected2) = Setup::from_query(&again);
    if setup2.to_query() != again {
        return Err(format!("the link does not round-trip: {again:?}"));
    }
    for r in &rejected2 {
        shown("URL state message (round trip)", r)?;
    }
    if let Err(e) = setup.scenario_toml() {
        shown("set-up error", &e.to_string())?;
    }
    Ok(())
}

const URL_DICT: &[&[u8]] = &[
    b"&",
    b"=",
    b"%",
    b"%00",
    b"%ff",
    b"%3Cscript%3E",
    b"<img src=x onerror=window.__pwned=1>",
    b"v=1",
    b"v=2",
    b"&scenario=custom&file=",
    b"&file=AAAA",
    b"&model=lagrange",
    b"&dt=1e-9",
    b"&duration=1e308",
    b"&roll_kp=nan",
    b"&compare=none",
    b"+",
    b"#",
    b"?",
    b"javascript:",
    b"\xff",
];

#[test]
fn fuzz_url_state() {
    let mut seeds = corpus("url");
    seeds.push(Setup::default().to_query().into_bytes());
    let target = Target {
        name: "url",
        seeds,
        dictionary: URL_DICT,
        check: &url_state,
    };
    assert_clean("url", &run(&target, budget(), seed_from_env(4)));
}

fn progress(bytes: &[u8]) -> Result<(), String> {
    let text = String::from_utf8_lossy(bytes);
    match Progress::from_json(&text) {
        Ok(p) => {
            let back = Progress::from_json(&p.to_json())
                .map_err(|e| format!("its own export is refused: {e}"))?;
            if back != p {
                return Err("the export does not round-trip".to_string());
            }
            Ok(())
        }
        Err(e) => shown("progress error", &e),
    }
}

const PROGRESS_DICT: &[&[u8]] = &[
    b"\"format\": \"quadlab-lessons-progress\"",
    b"\"version\": 1",
    b"\"version\": 4294967296",
    b"\"read\": []",
    b"\"solved\": {}",
    b"[",
    b"]",
    b"{",
    b"}",
    b"\"",
    b"\\u0000",
    b"\\ud800",
    b"<script>window.__pwned=1</script>",
    b"1e308",
    b"-1",
    b"null",
    b"true",
    b",",
    b":",
];

#[test]
fn fuzz_imported_progress() {
    let target = Target {
        name: "progress",
        seeds: corpus("progress"),
        dictionary: PROGRESS_DICT,
        check: &progress,
    };
    assert_clean("progress", &run(&target, budget(), seed_from_env(5)));
}

/// The suite's memory bound (`docs/untrusted-input.md`): the targets of this
/// binary, run one after another or in parallel, stay under it.
#[test]
fn fuzz_engine_mutations_stay_bounded() {
    use quadlab_fuzz::{MAX_INPUT_BYTES, Rng, mutate};
    let seeds = vec![b"abc".to_vec(), vec![b'x'; MAX_INPUT_BYTES]];
    let mut rng = Rng::new(7);
    for i in 0..2000 {
        let mut input = seeds[i % 2].clone();
        mutate(&mut rng, &mut input, &seeds, SCENARIO_DICT);
        assert!(input.len() <= MAX_INPUT_BYTES);
    }
    // A target that fails is reported, not hidden: every mutation of "ok"
    // that changes it fails this one.
    let failing = Target {
        name: "self-test",
        seeds: vec![b"ok".to_vec()],
        dictionary: &[],
        check: &|b: &[u8]| {
            if b == b"ok" {
                Ok(())
            } else {
                Err("changed".into())
            }
        },
    };
    let r = run(&failing, Budget::Inputs(10), 9);
    assert_eq!(r.inputs, 11);
    assert!(!r.failures.is_empty());
    let panicking = Target {
        name: "self-test-panic",
        seeds: vec![b"p".to_vec()],
        dictionary: &[],
        check: &|_: &[u8]| panic!("boom"),
    };
    let r = run(&panicking, Budget::Inputs(0), 9);
    assert_eq!(r.failures.len(), 1);
    assert_eq!(r.failures[0].1, "panicked");
}
