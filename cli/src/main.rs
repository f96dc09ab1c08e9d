//! `quadlab`: QuadLab's models, run headless.
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("--version") | Some("-V") => {
            println!("quadlab {}", quadlab_core::VERSION);
            ExitCode::SUCCESS
        }
        None | Some("--help") | Some("-h") => {
            println!("quadlab {}\nUsage: quadlab <COMMAND>\n\nOptions:\n  -V, --version  print the version\n  -h, --help     print this help", quadlab_core::VERSION);
            ExitCode::SUCCESS
        }
        Some(other) => {
            eprintln!("quadlab: unknown command '{other}' (try 'quadlab --help')");
            ExitCode::from(2)
        }
    }
}
