//! `cargo xtask`: QuadLab's one entry point for set-up, serving, testing and
//! benchmarks. CI calls the same verbs a person does (`.ci/run` runs
//! `cargo xtask test`).

mod bench;
mod csp;
mod dist;
mod firmware;
mod fuzz;
mod serve;
mod setup;
mod test;
mod wasm_opt;

use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "\
cargo xtask <COMMAND>

Commands:
  setup [--browser]        install the tools the lab needs (idempotent)
  serve [--release|--dev]  set up, then serve the lab at http://127.0.0.1:8080
                           (the release build; --dev: quicker rebuilds)
  dist [--lessons DIR] [--out DIR] [--base-path /course/]
                           build the lab as a static site for any host, with
                           DIR's lessons, offline after the first visit
  test [--only STAGE]      set up, then run every test stage (see --list)
  test --list              list the test stages
  bench                    print one JSON line per measured figure
  firmware build|size|flash|test
                           the STM32F3Discovery firmware: build (zero warnings),
                           flash/RAM sizes, probe-rs flash, host + QEMU tests
  fuzz [--minutes N] [--seed S]
                           the fuzz suite, longer and on fresh inputs (default 10 min)
  wasm-opt ARGS…          binaryen's wasm-opt behind a cache of optimised modules
                           (trunk runs it through the set-up's wrapper)
  csp INDEX_HTML           write the Content-Security-Policy into a built page
                           (trunk's post-build hook runs it)
";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("setup") => {
            let browser = args.iter().any(|a| a == "--browser");
            setup::ensure(if browser {
                setup::Needs::Test
            } else {
                setup::Needs::Serve
            })
        }
        Some("serve") => serve::serve(serve::Build::from_args(&args[1..])),
        Some("dist") => dist::main(&args[1..]),
        Some("test") => return test::main(&args[1..]),
        Some("bench") => bench::main(),
        Some("csp") => csp::main(&args[1..]),
        Some("wasm-opt") => wasm_opt::main(&args[1..]),
        Some("firmware") => firmware::main(&args[1..]),
        Some("fuzz") => fuzz::main(&args[1..]),
        Some("-h") | Some("--help") | Some("help") | None => {
            print!("{USAGE}");
            Ok(())
        }
        Some(other) => Err(anyhow::anyhow!("unknown command '{other}'\n\n{USAGE}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("xtask: error: {err:#}");
            ExitCode::FAILURE
        }
    }
}

/// The workspace root (the parent of `xtask/`).
pub fn root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().map(PathBuf::from).unwrap_or(manifest)
}
