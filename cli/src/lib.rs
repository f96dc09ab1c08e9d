//! The `quadlab` command: QuadLab's models, run headless.
//!
//! [`run`] is the whole program minus the process: it takes the arguments
//! and writes to `out`, so tests drive it without spawning anything.

use std::ffi::OsString;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use clap::{Parser, Subcommand};
use nalgebra::{IsometryMatrix3, Matrix3, Vector3};
use quadlab_core::bench::Workload;
use quadlab_core::kinematics::dh::{DhLink, DhTable, JointKind};
use quadlab_core::model::lagrange;
use quadlab_core::model::params::VehicleParams;
use serde::Deserialize;
use serde_json::json;
use toml::Spanned;

pub use quadlab_lab::{csv, lessons, read, scenario};
pub mod bridge;
pub mod mavlink;
pub mod sitl;
pub mod sweep;
pub mod tools;

use quadlab_lab::run::Run;
use scenario::{Scenario, Source, VehicleFile};

#[derive(Debug, Parser)]
#[command(
    name = "quadlab",
    version = quadlab_core::VERSION,
    about = "QuadLab's models, run headless",
    disable_help_subcommand = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario file and write CSV (see docs/scenarios.md).
    Simulate {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// Write the CSV here instead of stdout.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Forward kinematics of a Denavit–Hartenberg chain (default: the paper's Table 1), as JSON.
    #[command(allow_negative_numbers = true)]
    Dh {
        /// Joint values, one per link [rad for revolute, m for prismatic].
        #[arg(required = true, num_args = 1..)]
        q: Vec<f64>,
        /// A DH table file (TOML, `[[links]]` tables).
        #[arg(long)]
        table: Option<PathBuf>,
    },
    /// Mass matrix M and Coriolis matrix C of the Euler–Lagrange model, as JSON.
    Lagrange {
        /// A file with a `[vehicle]` table (default: the default vehicle).
        #[arg(long)]
        vehicle: Option<PathBuf>,
        /// Euler angles φ,θ,ψ [rad], comma-separated.
        #[arg(long, allow_hyphen_values = true)]
        eta: String,
        /// Euler-angle rates φ̇,θ̇,ψ̇ [rad/s], comma-separated.
        #[arg(long, allow_hyphen_values = true)]
        eta_dot: String,
        /// Use the paper's printed M (22) and C (23).
        #[arg(long)]
        printed: bool,
    },
    /// Auto-tune the PIDs of a closed-loop scenario; print gains, margins,
    /// bandwidth and predicted step metrics as JSON.
    Tune {
        /// The scenario file (TOML) with a [controller] table.
        scenario: PathBuf,
        /// Write the gains into the scenario's [controller.<axis>] tables.
        #[arg(long)]
        write: bool,
    },
    /// Identify a low-order model from a recorded run (CSV); print JSON.
    Identify {
        /// A CSV with a header row, e.g. from `quadlab simulate`.
        run: PathBuf,
        /// 1: first order plus delay; 2: second order.
        #[arg(long, default_value_t = 2)]
        order: u8,
        /// Input column, or the difference of two columns `A-B`.
        #[arg(long, default_value = "u3-u1")]
        input: String,
        /// Output column.
        #[arg(long, default_value = "phi")]
        output: String,
        /// Sample time of the fit [s] (rows are picked every this much).
        #[arg(long, default_value_t = 0.01)]
        sample_time: f64,
        /// Fraction of the run, at its end, held out of the fit and predicted.
        #[arg(long, default_value_t = 0.3)]
        holdout: f64,
        /// Write the identified model into this scenario file's [identified] table.
        #[arg(long)]
        write: Option<PathBuf>,
    },
    /// Run a scenario many times over a grid (--set) or Monte-Carlo draws
    /// (--random) of its keys, on every core; one CSV summary row per run.
    #[command(allow_negative_numbers = true)]
    Sweep {
        /// The scenario file (TOML), closed loop with a reference step.
        scenario: PathBuf,
        /// Grid key: KEY=LO:HI:STEP, KEY=A,B,C or KEY=V (repeatable; every combination).
        #[arg(long = "set", value_name = "KEY=SPEC")]
        sets: Vec<String>,
        /// Monte-Carlo key: KEY=normal(MEAN,SD) or KEY=uniform(LO,HI) (repeatable).
        #[arg(long = "random", value_name = "KEY=DIST")]
        randoms: Vec<String>,
        /// Runs per grid point (fresh draws each).
        #[arg(long, default_value_t = 1)]
        runs: u64,
        /// Seed of the draws: run i's draws depend only on it and i.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Worker threads (default: one per core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Run only slice I of N (1-based), e.g. for GNU parallel or a Slurm array.
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// Write the CSV here instead of stdout.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Measure steps per second of each model and integrator, and the
    /// protocol decoder's telemetry frames per second (JSON lines).
    Bench {
        /// Wall time per benchmark [s] (a model's workload is first run
        /// 0.5 s untimed, then timed twice this long; the faster run counts).
        #[arg(long, default_value_t = 0.5)]
        seconds: f64,
        /// Run only the benchmarks whose name starts with this.
        #[arg(long)]
        only: Option<String>,
    },
    /// Run the virtual quadcopter in real time, speaking the link protocol
    /// (docs/protocol.md) on a new pseudo-terminal or on stdin/stdout
    /// (see docs/sitl.md), and/or MAVLink over UDP (docs/mavlink.md).
    Sitl {
        /// Create a pseudo-terminal and print its path on the first stdout line.
        #[arg(long, conflicts_with = "stdio")]
        pty: bool,
        /// Also (or only) speak MAVLink 2 over UDP through the bridge:
        /// udpout:HOST:PORT (e.g. udpout:127.0.0.1:14550, where
        /// QGroundControl and MAVProxy listen) or udpin:HOST:PORT.
        #[arg(long, value_name = "ADDR")]
        mavlink: Option<mavlink::MavlinkAddr>,
        /// No ground-station HEARTBEAT for this long closes the lab link, and
        /// the vehicle's failsafe disarms it [s] (1-60).
        #[arg(long, default_value_t = 3.0, value_name = "SECONDS")]
        gcs_timeout: f64,
        /// Speak the protocol on stdin (commands) and stdout (reports); EOF ends the run.
        #[arg(long)]
        stdio: bool,
        /// Fly the paper's single-axis rig (the default).
        #[arg(long, conflicts_with = "free_flight")]
        rig: bool,
        /// Fly the free vehicle instead of the rig (it starts on a floor at z = 0).
        #[arg(long)]
        free_flight: bool,
        /// Seed of the simulated IMU and sonar noise.
        #[arg(long, default_value_t = 11)]
        seed: u64,
        /// Telemetry frames per second at boot and after "revert to
        /// defaults", 1-1000 (default: the vehicle's 50 Hz; the
        /// `telemetry_rate` parameter changes it later). Above 100 Hz the
        /// vehicle's control loop runs at that rate too (at most the 1 kHz
        /// plant step), with the roll gains and filter α derived for it.
        #[arg(long, value_name = "HZ",
              value_parser = clap::value_parser!(u32).range(1..=1000))]
        telemetry_hz: Option<u32>,
    },
    /// The MAVLink bridge in front of a lab-protocol serial device (a board,
    /// or a `quadlab sitl --pty` pseudo-terminal); see docs/mavlink.md.
    Bridge {
        /// The serial device (e.g. /dev/ttyACM0, or the path `quadlab sitl --pty` printed).
        #[arg(long, value_name = "PATH")]
        serial: PathBuf,
        /// MAVLink address: udpout:HOST:PORT or udpin:HOST:PORT.
        #[arg(long, value_name = "ADDR")]
        mavlink: mavlink::MavlinkAddr,
        /// Serial baud rate (a USB CDC port ignores it).
        #[arg(long, default_value_t = 115_200)]
        baud: u32,
        /// No ground-station HEARTBEAT for this long closes the lab link, and
        /// the vehicle's failsafe disarms it [s] (1-60).
        #[arg(long, default_value_t = 3.0, value_name = "SECONDS")]
        gcs_timeout: f64,
    },
    /// Lessons: check the lesson files, or build their static HTML pages (see lessons/README.md).
    Lessons {
        #[command(subcommand)]
        action: LessonsAction,
    },
}

#[derive(Debug, Subcommand)]
enum LessonsAction {
    /// Check every lesson in DIR; print `file:line:col: message` per problem.
    Check {
        /// The lessons folder.
        #[arg(default_value = "lessons")]
        dir: PathBuf,
    },
    /// Write one standalone HTML page per lesson in DIR, plus an index, to OUT
    /// (readable and printable without the app's wasm).
    Build {
        /// The lessons folder.
        #[arg(default_value = "lessons")]
        dir: PathBuf,
        /// Where to write the pages (e.g. dist/lessons).
        #[arg(long)]
        out: PathBuf,
    },
}

/// The lessons stylesheet of the app, inlined into the static pages; its font
/// address is rewritten for pages one folder below the app (`dist/lessons/`).
fn static_lessons_css() -> String {
    include_str!("../../web/style/lessons.css").replace("url(\"fonts/", "url(\"../fonts/")
}

/// clap's error as one line: its first line with the lines that follow up
/// to the usage (the names of missing arguments), joined by spaces, e.g.
/// "the following required arguments were not provided: --eta <ETA>
/// --eta-dot <ETA_DOT>".
fn clap_message(rendered: &str) -> String {
    let mut lines = rendered
        .lines()
        .take_while(|l| !l.trim().is_empty() && !l.starts_with("Usage:"))
        .map(str::trim);
    let mut message = lines
        .next()
        .unwrap_or("invalid arguments")
        .trim_start_matches("error: ")
        .to_string();
    for l in lines {
        message.push(' ');
        message.push_str(l);
    }
    message
}

/// Runs `quadlab` with `args` (without the program name), writing results to
/// `out`. Help and version go to `out` too. Errors are one line each.
pub fn run(args: impl IntoIterator<Item = OsString>, out: &mut dyn Write) -> Result<()> {
    let argv = std::iter::once(OsString::from("quadlab")).chain(args);
    let cli = match Cli::try_parse_from(argv) {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                write!(out, "{}", e.render())?;
                return Ok(());
            }
            bail!(
                "{} (try 'quadlab --help')",
                clap_message(&e.render().to_string())
            );
        }
    };
    match cli.command {
        None => {
            use clap::CommandFactory;
            write!(out, "{}", Cli::command().render_help())?;
            Ok(())
        }
        Some(Command::Simulate {
            scenario,
            out: out_path,
        }) => simulate(&scenario, out_path.as_deref(), out),
        Some(Command::Dh { q, table }) => dh(&q, table.as_deref(), out),
        Some(Command::Sitl {
            pty,
            stdio,
            mavlink,
            gcs_timeout,
            free_flight,
            seed,
            telemetry_hz,
            ..
        }) => {
            let link = match (pty, stdio, mavlink) {
                (true, _, _) => Some(sitl::Link::Pty),
                (_, true, _) => Some(sitl::Link::Stdio),
                (_, _, Some(_)) => None,
                _ => bail!(
                    "sitl: choose a link: --pty (a new pseudo-terminal), --stdio, or --mavlink ADDR"
                ),
            };
            let plant = if free_flight {
                quadlab_lab::virtual_quad::VirtualPlant::FreeFlight
            } else {
                quadlab_lab::virtual_quad::VirtualPlant::Rig
            };
            let options = sitl::SitlOptions {
                link,
                mavlink,
                gcs_timeout_s: mavlink::check_gcs_timeout(gcs_timeout)?,
                plant,
                seed,
                telemetry_rate_hz: telemetry_hz,
            };
            sitl::run(options, out)
        }
        Some(Command::Bridge {
            serial,
            mavlink,
            baud,
            gcs_timeout,
        }) => bridge::run(
            &serial,
            baud,
            mavlink,
            mavlink::check_gcs_timeout(gcs_timeout)?,
        ),
        Some(Command::Lagrange {
            vehicle,
            eta,
            eta_dot,
            printed,
        }) => lagrange_matrices(vehicle.as_deref(), &eta, &eta_dot, printed, out),
        Some(Command::Tune { scenario, write }) => tools::tune(&scenario, write, out),
        Some(Command::Identify {
            run,
            order,
            input,
            output,
            sample_time,
            holdout,
            write,
        }) => tools::identify(
            &run,
            &tools::IdentifyArgs {
                order,
                input: &input,
                output: &output,
                sample_time_s: sample_time,
                holdout,
                write: write.as_deref(),
            },
            out,
        ),
        Some(Command::Sweep {
            scenario,
            sets,
            randoms,
            runs,
            seed,
            jobs,
            shard,
            out: out_path,
        }) => {
            let args = sweep::SweepArgs {
                scenario: &scenario,
                sets: &sets,
                randoms: &randoms,
                runs,
                seed,
                jobs,
                shard: shard.as_deref(),
            };
            match out_path {
                Some(p) => {
                    let mut f = std::io::BufWriter::new(
                        std::fs::File::create(&p)
                            .with_context(|| format!("creating {}", p.display()))?,
                    );
                    sweep::sweep(&args, &mut f)
                }
                None => sweep::sweep(&args, out),
            }
        }
        Some(Command::Bench { seconds, only }) => {
            let only = only.as_deref().unwrap_or("");
            bench(seconds, only, out)?;
            tools::bench_closed_loop(seconds, only, out)
        }
        Some(Command::Lessons {
            action: LessonsAction::Check { dir },
        }) => Ok(lessons::check_command(&dir, out)?),
        Some(Command::Lessons {
            action: LessonsAction::Build { dir, out: out_dir },
        }) => {
            let written =
                lessons::render::build_static(&dir, &out_dir, &static_lessons_css(), out)?;
            writeln!(
                out,
                "wrote {} page(s) to {}",
                written.len(),
                out_dir.display()
            )?;
            Ok(())
        }
    }
}

fn simulate(path: &Path, out_path: Option<&Path>, out: &mut dyn Write) -> Result<()> {
    let text = read(path)?;
    let name = path.display().to_string();
    let scenario = Scenario::parse(&Source {
        name: &name,
        text: &text,
    })?;
    match out_path {
        None => write_run(scenario, &mut std::io::BufWriter::new(out)),
        Some(p) => {
            let file = std::fs::File::create(p)
                .with_context(|| format!("cannot create {}", p.display()))?;
            write_run(scenario, &mut std::io::BufWriter::new(file))
        }
    }
}

/// Runs `scenario` to its end, writing the CSV to `out`; then prints the
/// closed loop's diagnostics (clamping and saturation counts) as one JSON
/// line on stderr, also when a step failed. Rows already written stay
/// written if the run stops early; the error names time and variable.
fn write_run(scenario: Scenario, out: &mut dyn Write) -> Result<()> {
    let total = scenario.n_steps;
    let mut run = Run::start(scenario)?;
    let mut progress = Progress::new(total, "step");
    let result = match csv::write_run_observed(out, &mut run, |n| progress.step(n)) {
        Ok(()) => Ok(()),
        Err(csv::WriteRunError::Run(e)) => Err(e),
        Err(e @ csv::WriteRunError::Write(_)) => return Err(e.into()),
    };
    out.flush().context("writing output")?;
    if let Some(d) = run.diagnostics() {
        eprintln!(
            "{{\"clamped_commands\":{},\"saturated_ticks\":{},\"ticks\":{}}}",
            d.clamped_commands, d.saturated_ticks, d.ticks
        );
    }
    Ok(result?)
}

/// A progress line on stderr for a long run: after the first
/// [`Progress::QUIET`], every [`Progress::EVERY`], steps done, total and the
/// time left at the rate so far.
pub(crate) struct Progress {
    total: u64,
    /// What is counted, as the line names it (`step`, `sweep run`).
    what: &'static str,
    started: Instant,
    last: Instant,
}

impl Progress {
    /// Runs shorter than this print nothing.
    const QUIET: Duration = Duration::from_secs(3);
    /// How often a long run reports.
    const EVERY: Duration = Duration::from_secs(5);

    pub(crate) fn new(total: u64, what: &'static str) -> Progress {
        let now = Instant::now();
        Progress {
            total,
            what,
            started: now,
            last: now,
        }
    }

    fn step(&mut self, n: u64) {
        // Reading the clock every step would cost more than the step.
        if n.is_multiple_of(4096) {
            self.report(n);
        }
    }

    /// Prints the line if it is due: `n` of the total are done.
    pub(crate) fn report(&mut self, n: u64) {
        let now = Instant::now();
        let elapsed = now.duration_since(self.started);
        if elapsed < Self::QUIET || now.duration_since(self.last) < Self::EVERY {
            return;
        }
        self.last = now;
        let done = n as f64 / self.total.max(1) as f64;
        let left_s = elapsed.as_secs_f64() * (1.0 - done) / done.max(1e-9);
        eprintln!(
            "quadlab: {} {n} of {} ({:.0} %), about {left_s:.0} s left",
            self.what,
            self.total,
            100.0 * done
        );
    }
}

fn rows(m: &Matrix3<f64>) -> serde_json::Value {
    json!([
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]]
    ])
}

/// `{"rotation": [[..]], "translation": [x, y, z]}`, keys in that order.
fn frame_json(f: &IsometryMatrix3<f64>) -> String {
    let t = f.translation.vector;
    format!(
        "{{\"rotation\":{},\"translation\":{}}}",
        rows(f.rotation.matrix()),
        json!([t.x, t.y, t.z])
    )
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DhFile {
    links: Vec<DhLinkTable>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DhLinkTable {
    #[serde(default)]
    d: f64,
    #[serde(default)]
    a: f64,
    theta: Option<f64>,
    theta_deg: Option<f64>,
    alpha: Option<f64>,
    alpha_deg: Option<f64>,
    joint: Option<Spanned<String>>,
    /// Free label, e.g. "pitch".
    #[serde(default)]
    #[allow(dead_code)]
    name: Option<String>,
}

fn angle(name: &str, rad: Option<f64>, deg: Option<f64>, link_idx: usize) -> Result<f64> {
    match (rad, deg) {
        (Some(_), Some(_)) => bail!("links[{link_idx}]: give {name} or {name}_deg, not both"),
        (Some(r), None) => Ok(r),
        (None, Some(d)) => Ok(d.to_radians()),
        (None, None) => Ok(0.0),
    }
}

/// Parses a DH table file (`docs/scenarios.md`).
pub fn parse_dh_table(src: &Source) -> Result<DhTable> {
    let file: DhFile = src.parse()?;
    let mut links = Vec::with_capacity(file.links.len());
    for (i, l) in file.links.iter().enumerate() {
        let joint = match l.joint.as_ref().map(|j| (j.get_ref().as_str(), j.span())) {
            None | Some(("revolute", _)) => JointKind::Revolute,
            Some(("prismatic", _)) => JointKind::Prismatic,
            Some((other, span)) => bail!(
                "{}: links[{i}].joint: must be \"revolute\" or \"prismatic\", got '{other}' (line {})",
                src.name,
                src.line_of(span.start)
            ),
        };
        let theta =
            angle("theta", l.theta, l.theta_deg, i).map_err(|e| anyhow!("{}: {e}", src.name))?;
        let alpha =
            angle("alpha", l.alpha, l.alpha_deg, i).map_err(|e| anyhow!("{}: {e}", src.name))?;
        links.push(DhLink {
            d_m: l.d,
            a_m: l.a,
            theta_rad: theta,
            alpha_rad: alpha,
            joint,
        });
    }
    DhTable::new(&links).map_err(|e| anyhow!("{}: {e}", src.name))
}

fn dh(q: &[f64], table: Option<&Path>, out: &mut dyn Write) -> Result<()> {
    let table = match table {
        None => DhTable::paper_table1(),
        Some(p) => {
            let text = read(p)?;
            let name = p.display().to_string();
            parse_dh_table(&Source {
                name: &name,
                text: &text,
            })?
        }
    };
    let frames = table.forward_kinematics(q).map_err(|e| anyhow!("{e}"))?;
    let tool = frame_json(&frames.base_from_tool());
    let list: Vec<String> = frames.frames().iter().map(frame_json).collect();
    // `{"rotation": .., "translation": .., "frames": [..]}`, keys in the documented order.
    writeln!(
        out,
        "{},\"frames\":[{}]}}",
        &tool[..tool.len() - 1],
        list.join(",")
    )?;
    Ok(())
}

fn parse_triple(flag: &str, s: &str) -> Result<Vector3<f64>> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        bail!("{flag}: expected three comma-separated numbers, got '{s}'");
    }
    let mut v = [0.0; 3];
    for (slot, p) in v.iter_mut().zip(&parts) {
        *slot = p
            .parse::<f64>()
            .map_err(|_| anyhow!("{flag}: '{p}' is not a number"))?;
        if !slot.is_finite() {
            bail!("{flag}: '{p}' is not finite");
        }
    }
    Ok(Vector3::from(v))
}

fn lagrange_matrices(
    vehicle: Option<&Path>,
    eta: &str,
    eta_dot: &str,
    printed: bool,
    out: &mut dyn Write,
) -> Result<()> {
    let params = match vehicle {
        None => VehicleParams::default(),
        Some(p) => {
            let text = read(p)?;
            let name = p.display().to_string();
            let src = Source {
                name: &name,
                text: &text,
            };
            src.parse::<VehicleFile>()?.params(&src)?
        }
    };
    let eta = parse_triple("--eta", eta)?;
    let eta_dot = parse_triple("--eta-dot", eta_dot)?;
    let (m, c) = if printed {
        let mm = params.mass_kg() / 4.0;
        let l = params.arm_length_m();
        (
            lagrange::mass_matrix_eq22_printed(mm, l, &eta),
            lagrange::coriolis_matrix_eq23_printed(mm, l, &eta, &eta_dot),
        )
    } else {
        let i = params.inertia_kg_m2();
        (
            lagrange::mass_matrix(&i, &eta),
            lagrange::coriolis_matrix(&i, &eta, &eta_dot),
        )
    };
    writeln!(out, "{{\"M\":{},\"C\":{}}}", rows(&m), rows(&c))?;
    Ok(())
}

fn bench(seconds: f64, only: &str, out: &mut dyn Write) -> Result<()> {
    if !(seconds.is_finite() && seconds > 0.0) {
        bail!("--seconds: must be > 0, got {seconds}");
    }
    let budget = Duration::from_secs_f64(seconds);
    // The core's fixed workloads: the browser build times the same ones.
    for (name, kind, integrator) in quadlab_core::bench::WORKLOADS {
        if !name.starts_with(only) {
            continue;
        }
        let workload = Workload::new(kind, integrator).map_err(|e| anyhow!("{name}: {e}"))?;
        let clock = Instant::now();
        let sps = workload
            .steps_per_second(seconds, || clock.elapsed().as_secs_f64())
            .map_err(|e| anyhow!("{name}: {e}"))?;
        writeln!(
            out,
            "{{\"name\":{},\"steps_per_second\":{}}}",
            json!(name),
            sps.round() as u64
        )?;
    }
    if "newton-euler-rk4-flat".starts_with(only) {
        bench_flat(budget, out)?;
    }
    if "protocol-decode-telemetry".starts_with(only) {
        bench_decode(budget, out)?;
    }
    Ok(())
}

/// The protocol decoder on the core's telemetry stream
/// (`quadlab_core::bench::protocol`, encoded by the real encoder), a fresh
/// decoder per pass as the ground has after connecting: telemetry frames
/// decoded per second of wall time. Every pass must decode every frame.
fn bench_decode(budget: Duration, out: &mut dyn Write) -> Result<()> {
    use quadlab_core::bench::protocol::{STREAM_FRAMES, TelemetryStream};
    let stream = TelemetryStream::new().map_err(|e| anyhow!("protocol-decode-telemetry: {e}"))?;
    let start = Instant::now();
    let mut frames: u64 = 0;
    while frames == 0 || start.elapsed() < budget {
        let count = std::hint::black_box(&stream).decode();
        if count.telemetry as usize != STREAM_FRAMES || count.other != 0 {
            bail!("protocol-decode-telemetry: a pass decoded {count:?}");
        }
        std::hint::black_box(count.seq_sum);
        frames += u64::from(count.telemetry);
    }
    let per_s = frames as f64 / start.elapsed().as_secs_f64();
    writeln!(
        out,
        "{}",
        json!({"name": "protocol-decode-telemetry", "value": per_s.round() as u64, "unit": "frames/s",
            "bytes_per_frame": (stream.bytes().len() as f64 / STREAM_FRAMES as f64 * 10.0).round() / 10.0})
    )?;
    Ok(())
}

/// The core's Newton–Euler RK4 against the flat reference RK4 of the same
/// model (`quadlab_core::bench::flat`), batch for batch in turn within one
/// time budget, so both see the same machine load: prints the flat one's
/// steps/s and the core's ratio to it, the median over the pairs of
/// batches of flat time / core time. Times are the thread's CPU time where
/// the system has it (Unix): on a shared machine a batch preempted for
/// another process's work does not count that work.
fn bench_flat(budget: Duration, out: &mut dyn Write) -> Result<()> {
    use quadlab_core::bench::flat::FlatWorkload;
    let name = "newton-euler-rk4";
    let core = Workload::named(name)
        .ok_or_else(|| anyhow!("{name}: unknown workload"))?
        .map_err(|e| anyhow!("{name}: {e}"))?;
    let flat = FlatWorkload::new();
    let mut flat_s = 0.0;
    let mut ratios = Vec::new();
    let (mut core_min, mut flat_min) = (f64::INFINITY, f64::INFINITY);
    let start = Instant::now();
    while ratios.is_empty() || start.elapsed() < budget {
        let t = thread_cpu_s();
        std::hint::black_box(core.run_batch().map_err(|e| anyhow!("{name}: {e}"))?);
        let core_batch = thread_cpu_s() - t;
        let t = thread_cpu_s();
        let roll = flat.run_batch();
        std::hint::black_box(roll.ok_or_else(|| anyhow!("{name}-flat: singular"))?);
        let flat_batch = thread_cpu_s() - t;
        flat_s += flat_batch;
        core_min = core_min.min(core_batch);
        flat_min = flat_min.min(flat_batch);
        ratios.push(flat_batch / core_batch.max(1e-12));
    }
    let steps = (ratios.len() as u64 * u64::from(quadlab_core::bench::BATCH_STEPS)) as f64;
    ratios.sort_by(f64::total_cmp);
    let median = ratios[ratios.len() / 2];
    writeln!(
        out,
        "{{\"name\":\"newton-euler-rk4-flat\",\"steps_per_second\":{}}}",
        (steps / flat_s).round() as u64
    )?;
    writeln!(
        out,
        "{}",
        json!({"name": "newton-euler-rk4-to-flat", "value": (median * 1000.0).round() / 1000.0, "unit": "ratio", "pairs": ratios.len(), "best_of_each": (flat_min / core_min * 1000.0).round() / 1000.0})
    )?;
    Ok(())
}

/// The calling thread's CPU time \[s\] (Unix), else the wall clock since
/// the first call.
fn thread_cpu_s() -> f64 {
    #[cfg(unix)]
    {
        let t = rustix::time::clock_gettime(rustix::time::ClockId::ThreadCPUTime);
        t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
    }
    #[cfg(not(unix))]
    {
        static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
        START.get_or_init(Instant::now).elapsed().as_secs_f64()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn repo_root() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
    }

    fn run_args(args: &[&str]) -> Result<String> {
        let mut out = Vec::new();
        run(args.iter().map(OsString::from), &mut out)?;
        Ok(String::from_utf8(out)?)
    }

    #[track_caller]
    fn check_ok(args: &[&str]) -> String {
        match run_args(args) {
            Ok(s) => s,
            Err(e) => panic!("{args:?} failed: {e:#}"),
        }
    }

    #[track_caller]
    fn check_err(args: &[&str]) -> String {
        match run_args(args) {
            Ok(s) => panic!("{args:?} succeeded: {s}"),
            Err(e) => {
                let msg = format!("{e:#}");
                assert!(!msg.contains('\n'), "not one line: {msg}");
                msg
            }
        }
    }

    #[test]
    fn lessons_build_writes_static_pages() {
        let out_dir =
            std::env::temp_dir().join(format!("quadlab-lessons-static-{}", std::process::id()));
        let lessons = repo_root().join("lessons");
        let said = check_ok(&[
            "lessons",
            "build",
            lessons.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(said.starts_with("wrote "), "{said}");
        let index = std::fs::read_to_string(out_dir.join("index.html")).unwrap();
        assert!(
            index.contains("href=\"frames-and-rotation.html\""),
            "{index}"
        );
        let page = std::fs::read_to_string(out_dir.join("frames-and-rotation.html")).unwrap();
        assert!(page.contains("<math"), "no MathML");
        assert!(page.contains("@media print"), "no print stylesheet");
        assert!(
            page.contains("url(\"../fonts/latinmodern-math.otf\")"),
            "font address"
        );
        assert!(page.contains("class=\"widget\""), "no widget fallback");
        assert!(!page.contains("<script"), "a static page needs no script");
        let broken = repo_root().join("lab/tests/fixtures/lessons-broken");
        let err = check_err(&[
            "lessons",
            "build",
            broken.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(err.contains("no pages written"), "{err}");
        let _ = std::fs::remove_dir_all(&out_dir);
    }

    fn temp_file(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("quadlab-cli-test-{}", std::process::id()));
        assert!(std::fs::create_dir_all(&dir).is_ok());
        let p = dir.join(name);
        assert!(std::fs::write(&p, text).is_ok());
        p
    }

    #[test]
    fn version_and_help() {
        assert_eq!(
            check_ok(&["--version"]),
            format!("quadlab {}\n", quadlab_core::VERSION)
        );
        assert!(check_ok(&["--help"]).contains("Usage: quadlab"));
        assert!(check_ok(&[]).contains("Usage: quadlab"));
        assert_eq!(
            check_err(&["frob"]),
            "unrecognized subcommand 'frob' (try 'quadlab --help')"
        );
    }

    #[test]
    fn simulate_writes_the_documented_csv() {
        let p = repo_root().join("examples/scenarios/roll-step.toml");
        let csv = check_ok(&["simulate", &p.to_string_lossy()]);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "t,x,y,z,vx,vy,vz,phi,theta,psi,p,q,r,w1,w2,w3,w4");
        // duration 1.5 s at dt 1 ms: rows for n = 0..=1500.
        assert_eq!(lines.len(), 1 + 1501);
        let row = |n: usize| -> Vec<f64> {
            lines[1 + n]
                .split(',')
                .filter_map(|v| v.parse().ok())
                .collect()
        };
        assert_eq!(
            row(0),
            vec![
                0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 620.6, 620.6,
                620.6, 620.6
            ]
        );
        // The switch at t = 0.5 s is exactly at step 500, and t = 0.6 s at step 600.
        assert_eq!(row(499)[13..], [620.6, 620.6, 620.6, 620.6]);
        assert_eq!(row(500)[13..], [610.0, 620.6, 631.0, 620.6]);
        assert_eq!(row(599)[13..], [610.0, 620.6, 631.0, 620.6]);
        assert_eq!(row(600)[13..], [620.6, 620.6, 620.6, 620.6]);
        for n in 0..=1500 {
            // t = n / 1000 exactly as written: shortest decimal, no 0.009000000000000001.
            assert_eq!(
                lines[1 + n].split(',').next(),
                Some(format!("{}", n as f64 / 1000.0).as_str())
            );
        }
        assert!(lines[10].starts_with("0.009,"));
        // The roll torque made a positive roll rate p (eq. 9 row 1, paper-eq9 layout).
        assert!(row(1500)[10] > 0.1 && row(1500)[7] > 0.1);
        // --out writes the same bytes.
        let out = std::env::temp_dir().join(format!("quadlab-cli-out-{}.csv", std::process::id()));
        check_ok(&[
            "simulate",
            &p.to_string_lossy(),
            "--out",
            &out.to_string_lossy(),
        ]);
        assert_eq!(
            std::fs::read_to_string(&out).ok().as_deref(),
            Some(csv.as_str())
        );
    }

    #[test]
    fn every_example_scenario_runs() {
        let Ok(dir) = std::fs::read_dir(repo_root().join("examples/scenarios")) else {
            panic!("no examples")
        };
        let mut n = 0;
        for entry in dir.flatten() {
            let p = entry.path();
            let name = p.to_string_lossy().to_string();
            if name.ends_with("pitch-to-singularity.toml") {
                let msg = check_err(&["simulate", &name, "--out", "/dev/null"]);
                assert!(msg.contains("Euler-angle singularity at t = 0.5"), "{msg}");
            } else {
                check_ok(&["simulate", &name, "--out", "/dev/null"]);
            }
            n += 1;
        }
        assert!(n >= 4);
    }

    const BASE: &str = "model = \"newton-euler\"\ndt = 0.001\nduration = 0.01\n";
    const INPUT: &str = "\n[[inputs]]\nt = 0.0\nrotor_speeds = [620.6, 620.6, 620.6, 620.6]\n";

    #[track_caller]
    fn check_scenario_error(body: &str, expected: &str) {
        let p = temp_file("bad.toml", body);
        let msg = check_err(&["simulate", &p.to_string_lossy()]);
        let msg = msg
            .split_once("bad.toml: ")
            .map(|(_, m)| m.to_string())
            .unwrap_or(msg);
        assert_eq!(msg, expected);
    }

    #[test]
    fn scenario_errors_name_key_and_line() {
        check_scenario_error(
            &format!("{BASE}\n[vehicle]\nmass = -1\n{INPUT}"),
            "vehicle.mass: must be > 0, got -1 (line 6)",
        );
        check_scenario_error(
            &format!("{BASE}\n[vehicle]\npreset = \"x\"\ninertia = [1.0, 1.0, 3.0]\n{INPUT}"),
            "vehicle.inertia: principal moments must satisfy the triangle inequality, got [1, 1, 3] (line 7)",
        );
        check_scenario_error(
            &format!("{BASE}\n[vehicle]\nmas = 1\n{INPUT}"),
            "vehicle.mas: unknown field `mas`, expected one of `preset`, `mass`, `gravity`, `arm_length`, `thrust_coefficient`, `torque_coefficient`, `linear_drag`, `inertia`, `motors` (line 6)",
        );
        check_scenario_error(
            &format!("model = \"nope\"\ndt = 0.001\nduration = 1.0\n{INPUT}"),
            "model: unknown model 'nope', expected one of newton-euler, newton-euler-printed, lagrange, lagrange-printed, rig-single-axis (line 1)",
        );
        check_scenario_error(
            &format!("dt = -0.001\nduration = 1.0\n{INPUT}"),
            "dt: must be > 0, got -0.001 (line 1)",
        );
        check_scenario_error(
            &format!("{BASE}\n[[inputs]]\nt = 0.0\nrotor_speeds = [1.0, -5.0, 1.0, 1.0]\n"),
            "inputs[0].rotor_speeds[1]: must be finite and >= 0, got -5 (line 7)",
        );
        check_scenario_error(
            &format!("{BASE}\n[[inputs]]\nt = 0.0\nrotor_speeds = [1.0, 1.0, 1.0]\n"),
            "inputs.rotor_speeds: invalid length 3, expected an array of length 4 (line 7)",
        );
        check_scenario_error(
            &format!("{BASE}\n[[inputs]]\nt = 0.5\nrotor_speeds = [1.0, 1.0, 1.0, 1.0]\n"),
            "inputs[0].t: the first input must start at t = 0, got 0.5 (line 6)",
        );
        check_scenario_error(
            &format!("{BASE}\n[[vehicle.motors]]\nposition = [0.0, 0.0]\nspin = \"ccw\"\n{INPUT}"),
            "vehicle.motors: need exactly 4 [[vehicle.motors]] tables, got 1 (line 5)",
        );
        check_scenario_error(
            &format!("{BASE}\n[initial]\neuler = [0.0, 1.5707963, 0.0]\n{INPUT}"),
            "initial.euler[1]: |theta| must be < 89.5 deg (ZYX singularity), got 1.5707963 (line 6)",
        );
        check_scenario_error("dt = 0.001\n", "missing field `duration` (line 1)");
        check_scenario_error(
            &format!("dt = \"fast\"\nduration = 1.0\n{INPUT}"),
            "dt: invalid type: string \"fast\", expected f64 (line 1)",
        );
    }

    #[test]
    fn motor_errors_point_at_the_motor() {
        let mut body = format!("{BASE}\n");
        let positions = ["[0.0, -0.2]", "[0.2, 0.0]", "[0.0, 0.0]", "[-0.2, 0.0]"];
        let spins = ["ccw", "cw", "ccw", "cw"];
        for (p, s) in positions.iter().zip(spins) {
            body.push_str(&format!(
                "[[vehicle.motors]]\nposition = {p}\nspin = \"{s}\"\n"
            ));
        }
        body.push_str(INPUT);
        // Motor index 2 is the third table (lines 11–13): its position is on line 12.
        check_scenario_error(
            &body,
            "vehicle.motors[2].position: must be finite and away from the centre of mass (line 12)",
        );
        let body =
            body.replace("[0.0, 0.0]", "[0.0, 0.2]")
                .replacen("spin = \"cw\"", "spin = \"up\"", 1);
        check_scenario_error(
            &body,
            "vehicle.motors.spin: must be \"ccw\" or \"cw\", got 'up' (line 10)",
        );
    }

    #[test]
    fn dh_prints_table1_and_takes_negative_numbers() {
        let out = check_ok(&["dh", "-0.3", "0.2", "-0.1"]);
        assert_eq!(out, check_ok(&["dh", "--", "-0.3", "0.2", "-0.1"]));
        assert!(out.starts_with("{\"rotation\":[["), "{out}");
        let Ok(v) = serde_json::from_str::<serde_json::Value>(&out) else {
            panic!("not JSON: {out}")
        };
        assert_eq!(v["frames"].as_array().map(Vec::len), Some(4));
        let q = Vector3::new(-0.3, 0.2, -0.1);
        let r = quadlab_core::kinematics::dh::table1_rotation_eq15(&q);
        for i in 0..3 {
            for j in 0..3 {
                let got = v["rotation"][i][j].as_f64().unwrap_or(f64::NAN);
                // JSON keeps every digit of an f64; the engine and closed form differ by rounding.
                assert!((got - r[(i, j)]).abs() < 1e-14);
            }
        }
        assert_eq!(
            check_err(&["dh", "1", "2"]),
            "expected 3 joint values, got 2"
        );
    }

    #[test]
    fn dh_reads_a_table_file() {
        let p = temp_file(
            "arm.toml",
            "[[links]]\na = 1.0\nname = \"shoulder\"\n[[links]]\na = 1.0\nalpha_deg = 90\n[[links]]\nd = 0.5\njoint = \"prismatic\"\n",
        );
        let out = check_ok(&[
            "dh",
            "1.5707963267948966",
            "-1.5707963267948966",
            "0.25",
            "--table",
            &p.to_string_lossy(),
        ]);
        let Ok(v) = serde_json::from_str::<serde_json::Value>(&out) else {
            panic!("not JSON: {out}")
        };
        let t: Vec<f64> = (0..3)
            .map(|i| v["translation"][i].as_f64().unwrap_or(f64::NAN))
            .collect();
        // Elbow at (0, 1, 0), tip at (1, 1, 0); then α = 90° turns the last z to −y: d = 0.75 along −y.
        assert!(
            (t[0] - 1.0).abs() < 1e-12 && (t[1] - 0.25).abs() < 1e-12 && t[2].abs() < 1e-12,
            "{t:?}"
        );
        let bad = temp_file("bad-dh.toml", "[[links]]\njoint = \"ball\"\n");
        let msg = check_err(&["dh", "0", "--table", &bad.to_string_lossy()]);
        assert!(
            msg.ends_with(
                "links[0].joint: must be \"revolute\" or \"prismatic\", got 'ball' (line 2)"
            ),
            "{msg}"
        );
    }

    #[test]
    fn lagrange_prints_m_and_c() {
        let out = check_ok(&[
            "lagrange",
            "--eta",
            "-0.1,0.2,0.3",
            "--eta-dot",
            "0.1,-0.2,0.3",
        ]);
        assert!(out.starts_with("{\"M\":[["), "{out}");
        let Ok(v) = serde_json::from_str::<serde_json::Value>(&out) else {
            panic!("not JSON")
        };
        let m = |i: usize, j: usize| v["M"][i][j].as_f64().unwrap_or(f64::NAN);
        assert_eq!(m(0, 2), m(2, 0));
        assert_eq!(m(0, 0), 4.856e-3); // M11 = Ixx.
        let printed = check_ok(&[
            "lagrange",
            "--eta",
            "-0.1,0.2,0.3",
            "--eta-dot",
            "0.1,-0.2,0.3",
            "--printed",
        ]);
        let Ok(p) = serde_json::from_str::<serde_json::Value>(&printed) else {
            panic!("not JSON")
        };
        assert_ne!(p["M"][0][2], p["M"][2][0]);
        let vehicle = temp_file(
            "vehicle.toml",
            "[vehicle]\npreset = \"x\"\ninertia = [0.01, 0.01, 0.02]\n",
        );
        let out = check_ok(&[
            "lagrange",
            "--vehicle",
            &vehicle.to_string_lossy(),
            "--eta",
            "0,0,0",
            "--eta-dot",
            "0,0,0",
        ]);
        assert_eq!(
            out,
            "{\"M\":[[0.01,0.0,0.0],[0.0,0.01,0.0],[0.0,0.0,0.02]],\"C\":[[0.0,0.0,0.0],[0.0,0.0,0.0],[0.0,0.0,0.0]]}\n"
        );
        assert_eq!(
            check_err(&["lagrange", "--eta", "1,2", "--eta-dot", "0,0,0"]),
            "--eta: expected three comma-separated numbers, got '1,2'"
        );
    }

    /// The TOML blocks of `docs/scenarios.md`, in order.
    fn doc_toml_blocks() -> Vec<String> {
        let Ok(doc) = std::fs::read_to_string(repo_root().join("docs/scenarios.md")) else {
            panic!("no docs")
        };
        doc.split("```toml\n")
            .skip(1)
            .filter_map(|b| b.split_once("```").map(|(t, _)| t.to_string()))
            .collect()
    }

    #[test]
    fn docs_examples_are_valid() {
        let blocks = doc_toml_blocks();
        assert_eq!(
            blocks.len(),
            3,
            "expected the scenario, closed-loop and DH table examples"
        );
        let closed = temp_file("doc-closed.toml", &blocks[1]);
        let csv = check_ok(&["simulate", &closed.to_string_lossy()]);
        assert_eq!(csv.lines().count(), 1 + 5001);
        let scenario = temp_file("doc-scenario.toml", &blocks[0]);
        let csv = check_ok(&["simulate", &scenario.to_string_lossy()]);
        assert_eq!(csv.lines().count(), 1 + 2001);
        let table = temp_file("doc-table.toml", &blocks[2]);
        check_ok(&["dh", "0.1", "--table", &table.to_string_lossy()]);
    }

    #[test]
    fn bench_prints_one_json_line_per_case() {
        let out = check_ok(&["bench", "--seconds", "0.001"]);
        let names: Vec<String> = out
            .lines()
            .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
            .filter(|v| v["steps_per_second"].as_u64().is_some_and(|n| n > 0))
            .filter_map(|v| v["name"].as_str().map(String::from))
            .collect();
        assert_eq!(
            names,
            [
                "newton-euler-rk4",
                "newton-euler-euler",
                "lagrange-rk4",
                "lagrange-euler",
                "lagrange-printed-rk4",
                "newton-euler-rk4-flat",
                "closed-loop-rk4"
            ]
        );
        let values: Vec<(String, String)> = out
            .lines()
            .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
            .filter(|v| v["value"].as_f64().is_some_and(|x| x > 0.0))
            .filter_map(|v| {
                Some((
                    v["name"].as_str()?.to_string(),
                    v["unit"].as_str()?.to_string(),
                ))
            })
            .collect();
        assert_eq!(
            values,
            [
                ("newton-euler-rk4-to-flat".to_string(), "ratio".to_string()),
                (
                    "protocol-decode-telemetry".to_string(),
                    "frames/s".to_string()
                ),
                ("autotune-4-axes".to_string(), "ms".to_string()),
                (
                    "closed-loop-10000-roll-steps-5s".to_string(),
                    "s".to_string()
                )
            ]
        );
        let only = check_ok(&["bench", "--seconds", "0.001", "--only", "lagrange-rk4"]);
        assert_eq!(only.lines().count(), 1, "{only}");
    }

    /// Columns of a CSV by header name.
    fn csv_columns(csv: &str) -> std::collections::HashMap<String, Vec<f64>> {
        let mut lines = csv.lines();
        let header: Vec<String> = lines
            .next()
            .unwrap_or("")
            .split(',')
            .map(String::from)
            .collect();
        let mut cols: std::collections::HashMap<String, Vec<f64>> =
            header.iter().map(|h| (h.clone(), Vec::new())).collect();
        for l in lines {
            for (h, v) in header.iter().zip(l.split(',')) {
                if let Some(c) = cols.get_mut(h) {
                    c.push(v.parse().unwrap_or(f64::NAN));
                }
            }
        }
        cols
    }

    fn example(name: &str) -> String {
        repo_root()
            .join("examples/scenarios")
            .join(name)
            .to_string_lossy()
            .to_string()
    }

    /// Acceptance: `fig8-roll-step` through the CLI: overshoot ≤ 10 %, 2 %
    /// settling within the tuned prediction and ≤ 3 s, final error ≤ 2 %.
    #[test]
    fn fig8_scenario_meets_the_acceptance() {
        let path = example("fig8-roll-step.toml");
        let csv = check_ok(&["simulate", &path]);
        assert_eq!(
            csv.lines().next(),
            Some(
                "t,x,y,z,vx,vy,vz,phi,theta,psi,p,q,r,w1,w2,w3,w4,phi_ref,theta_ref,psi_ref,z_ref,phi_est,theta_est,psi_est,u1,u2,u3,u4"
            )
        );
        let c = csv_columns(&csv);
        let (t, phi) = (&c["t"], &c["phi"]);
        let step = 10f64.to_radians();
        assert_eq!(c["phi_ref"][499], 0.0);
        assert!((c["phi_ref"][500] - step).abs() < 1e-15);
        let m = quadlab_core::analysis::metrics::step_metrics(
            t.iter().copied().zip(phi.iter().copied()),
            0.5,
            0.0,
            step,
        );
        let tune = check_ok(&["tune", &path]);
        let Ok(v) = serde_json::from_str::<serde_json::Value>(&tune) else {
            panic!("{tune}")
        };
        let roll = &v["axes"][0];
        assert_eq!(roll["axis"], "roll");
        let predicted = roll["predicted"]["settling_time_s"].as_f64().unwrap_or(0.0);
        let Some(settling) = m.settling_time_s else {
            panic!("{m:?}")
        };
        assert!(m.overshoot_pct <= 10.0, "{m:?}");
        // The prediction is sampled at the 10 ms control ticks: one tick of slack.
        assert!(
            settling <= predicted + 0.01 && settling <= 3.0,
            "{settling} vs {predicted}"
        );
        assert!(m.steady_state_error_pct.abs() <= 2.0, "{m:?}");
        // The tuner met its targets (within 10 %).
        assert!((roll["crossover_rad_s"].as_f64().unwrap_or(0.0) / 6.0 - 1.0).abs() < 0.1);
        assert!((roll["phase_margin_deg"].as_f64().unwrap_or(0.0) / 60.0 - 1.0).abs() < 0.1);
        assert!(c["u1"].iter().all(|u| (0.0..=100.0).contains(u)));
        // `quadlab bench` times this very scenario (core's bench::flight).
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        let Ok(scn) = Scenario::parse(&Source {
            name: &path,
            text: &text,
        }) else {
            panic!()
        };
        let Some(spec) = &scn.closed else { panic!() };
        let Ok((cfg, _)) = spec.tuned(&scn, true) else {
            panic!()
        };
        assert_eq!(Ok(cfg), quadlab_core::bench::flight::autotune_all_axes());
        let (Ok(a), Ok(b)) = (
            spec.simulator(&scn, cfg),
            quadlab_core::bench::flight::roll_step_simulator(cfg),
        ) else {
            panic!()
        };
        assert_eq!(a, b);
    }

    /// Acceptance: `fig9-roll-step-perturbed`: back inside the 2 % band after
    /// each disturbance (3 s, 9 s, 15 s; the random torque runs throughout),
    /// final error ≤ 2 %.
    #[test]
    fn fig9_scenario_recovers() {
        let csv = check_ok(&["simulate", &example("fig9-roll-step-perturbed.toml")]);
        let c = csv_columns(&csv);
        let step = 10f64.to_radians();
        for (t0, t1) in [(3.0, 9.0), (9.0, 15.0), (15.0, 21.0)] {
            let samples = c["t"]
                .iter()
                .copied()
                .zip(c["phi"].iter().copied())
                .filter(|(t, _)| *t < t1 - 1e-9);
            let m = quadlab_core::analysis::metrics::step_metrics(samples, t0, 0.0, step);
            assert!(m.settling_time_s.is_some(), "window from {t0}: {m:?}");
        }
        let last = c["phi"].last().copied().unwrap_or(f64::NAN);
        assert!(((last - step) / step).abs() <= 0.02, "{last}");
    }

    #[test]
    fn tune_write_puts_gains_into_the_scenario() {
        let text = std::fs::read_to_string(example("altitude-step.toml")).unwrap_or_default();
        let p = temp_file("tune-me.toml", &text);
        let before = check_ok(&["tune", &p.to_string_lossy()]);
        check_ok(&["tune", &p.to_string_lossy(), "--write"]);
        let written = std::fs::read_to_string(&p).unwrap_or_default();
        for axis in ["roll", "pitch", "yaw", "altitude"] {
            assert!(
                written.contains(&format!("[controller.{axis}]\nkp = ")),
                "{written}"
            );
        }
        // The comments survive, and re-tuning gives the same gains.
        assert!(written.starts_with("# An altitude step"));
        assert_eq!(check_ok(&["tune", &p.to_string_lossy()]), before);
        // With the gains in the file, simulate no longer tunes but runs the same.
        let a = check_ok(&["simulate", &example("altitude-step.toml")]);
        let b = check_ok(&["simulate", &p.to_string_lossy()]);
        assert_eq!(a, b);
        let c = csv_columns(&a);
        let m = quadlab_core::analysis::metrics::step_metrics(
            c["t"].iter().copied().zip(c["z"].iter().copied()),
            0.5,
            1.0,
            1.5,
        );
        assert!(
            m.overshoot_pct < 10.0 && m.steady_state_error_pct.abs() < 2.0,
            "{m:?}"
        );
    }

    /// Acceptance: identification of `square-wave-identification` from the
    /// estimated roll: parameters within 10 % of the simulated truth, and
    /// the NRMSE on the held-out last 30 % reported.
    #[test]
    fn identify_square_wave_run() {
        let run = std::env::temp_dir().join(format!("quadlab-sq-{}.csv", std::process::id()));
        let runs = run.to_string_lossy().to_string();
        check_ok(&[
            "simulate",
            &example("square-wave-identification.toml"),
            "--out",
            &runs,
        ]);
        let out = check_ok(&["identify", &runs, "--order", "2", "--output", "phi_est"]);
        let Ok(v) = serde_json::from_str::<serde_json::Value>(&out) else {
            panic!("{out}")
        };
        // Truth from the scenario: m g d = 0.468·9.81·0.1, the inertia about
        // the pivot I = Ixx + m d² = 4.856e-3 + 0.468·0.1² (parallel-axis
        // theorem), c = 5e-3, gain = L T'(50 %) / (m g d) with the example curve.
        let k = 0.468 * 9.81 * 0.1;
        let i = 4.856e-3 + 0.468 * 0.1 * 0.1_f64;
        let (wn, zeta) = ((k / i).sqrt(), 5e-3 / (2.0 * (k * i).sqrt()));
        let gain =
            0.225 * quadlab_core::model::actuator::ThrustCurve::example().slope_n_per_pct(50.0) / k;
        let m = &v["model"];
        let rel = |key: &str, truth: f64| (m[key].as_f64().unwrap_or(f64::NAN) / truth - 1.0).abs();
        assert!(rel("natural_frequency_rad_s", wn) < 0.1, "{out}");
        assert!(rel("damping_ratio", zeta) < 0.1, "{out}");
        assert!(rel("gain", gain) < 0.1, "{out}");
        let nrmse = v["fit"]["nrmse_holdout"].as_f64().unwrap_or(f64::NAN);
        assert!(nrmse < 0.05, "{out}");
        // Write-back into a scenario, which still parses.
        let text =
            std::fs::read_to_string(example("square-wave-identification.toml")).unwrap_or_default();
        let scn = temp_file("identified.toml", &text);
        check_ok(&[
            "identify",
            &runs,
            "--output",
            "phi_est",
            "--write",
            &scn.to_string_lossy(),
        ]);
        let written = std::fs::read_to_string(&scn).unwrap_or_default();
        assert!(
            written.contains("[identified]\norder = 2\ngain = "),
            "{written}"
        );
        check_ok(&["simulate", &scn.to_string_lossy(), "--out", "/dev/null"]);
        // First order on the rate.
        let out = check_ok(&["identify", &runs, "--order", "1", "--output", "p"]);
        assert!(out.contains("first-order-plus-delay"), "{out}");
    }

    #[test]
    fn identify_and_closed_loop_errors_are_clear() {
        let flat = temp_file(
            "flat.csv",
            "t,u3,u1,phi\n0,50,50,0\n0.01,50,50,0\n0.02,50,50,0\n",
        );
        let msg = check_err(&["identify", &flat.to_string_lossy()]);
        assert!(
            msg.ends_with("identify: 3 samples, need at least 20"),
            "{msg}"
        );
        let mut rows = String::from("t,u3,u1,phi\n");
        for i in 0..100 {
            rows.push_str(&format!(
                "{},50,50,{}\n",
                i as f64 * 0.01,
                (i as f64 * 0.1).sin()
            ));
        }
        let flat = temp_file("flat2.csv", &rows);
        let msg = check_err(&["identify", &flat.to_string_lossy()]);
        assert!(
            msg.ends_with(
                "identify: the input does not vary (no excitation); record a run with a square wave"
            ),
            "{msg}"
        );
        let msg = check_err(&["identify", &flat.to_string_lossy(), "--output", "theta"]);
        assert!(msg.contains("no column 'theta'"), "{msg}");
        check_scenario_error(
            &format!("{BASE}\n[controller]\nmode = \"fast\"\n"),
            "controller.mode: must be \"angle\" or \"cascaded\", got 'fast' (line 6)",
        );
        check_scenario_error(
            &format!("{BASE}\n[controller]\n[sensors]\nalpha = 1.5\n"),
            "sensors.alpha: must be in [0, 1), got 1.5 (line 7)",
        );
        check_scenario_error(
            &format!("{BASE}\n[controller]\n[[disturbance]]\nkind = \"gust\"\n"),
            "disturbance[0].kind: must be constant, step, impulse or random, got 'gust' (line 7)",
        );
        check_scenario_error(
            &format!("{BASE}\n[controller]\n[rig]\ninertia = -1.0\n"),
            "rig.inertia: must be > 0 kg m^2, got -1 (line 7)",
        );
        check_scenario_error(
            &format!("{BASE}\n[controller]\n[reference]\n[[reference.steps]]\nt = 1.0\n"),
            "reference.steps[0]: give exactly one of roll_deg, pitch_deg, yaw_deg, altitude (line 8)",
        );
        check_scenario_error(
            &format!("{BASE}{INPUT}\n[controller]\n"),
            "inputs: give [[inputs]] (open loop) or a [controller] table (closed loop), not both (line 5)",
        );
        // Unstable gains: a reported divergence naming time and variable, rows kept.
        let unstable = temp_file(
            "unstable.toml",
            "dt = 0.001\nduration = 20.0\n[initial]\nposition = [0.0, 0.0, 1.0]\n[controller]\n[controller.roll]\nkp = -0.05\n[reference]\n[[reference.steps]]\nt = 0.5\nroll_deg = 10.0\n",
        );
        let msg = check_err(&[
            "simulate",
            &unstable.to_string_lossy(),
            "--out",
            "/dev/null",
        ]);
        assert!(
            msg.starts_with("closed loop diverged at t = ") && msg.contains(": phi = "),
            "{msg}"
        );
    }
}
