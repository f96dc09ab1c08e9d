//! `cargo xtask serve`: trunk for people, and a tiny static server of `dist/`
//! for the end-to-end tests and benchmarks.

use anyhow::{Context, Result, bail};
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The address the lab is served on.
pub const ADDRESS: &str = "127.0.0.1";
/// The port `cargo xtask serve` uses.
pub const PORT: u16 = 8080;

/// Which build `cargo xtask serve` serves.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Build {
    /// `--dev`: cargo profile `serve` (Cargo.toml: dependencies at
    /// opt-level 3, the workspace at 1, no debug info, no wasm-opt), the
    /// quickest to rebuild after an edit.
    Serve,
    /// The published build (LTO, wasm-opt): the default, and `--release`.
    Release,
}

impl Build {
    /// What `cargo xtask serve` serves without `--release` or `--dev`: the
    /// release build, whose Simulator keeps real time at the display's
    /// frame rate, and whose artifacts the e2e and serve-watch stages share
    /// (README, "Measured", says what `--dev` was measured at).
    pub const DEFAULT: Build = Build::Release;

    /// The build `cargo xtask serve [--release | --dev]` asks for.
    pub fn from_args(args: &[String]) -> Build {
        if args.iter().any(|a| a == "--release") {
            Build::Release
        } else if args.iter().any(|a| a == "--dev") {
            Build::Serve
        } else {
            Build::DEFAULT
        }
    }

    /// The `trunk serve` arguments that select this build.
    pub fn trunk_args(self) -> &'static [&'static str] {
        match self {
            Build::Serve => &["--cargo-profile", "serve"],
            Build::Release => &["--release"],
        }
    }
}

/// Set up, then run `trunk serve` (rebuilding on change) until interrupted.
pub fn serve(build: Build) -> Result<()> {
    crate::setup::ensure(crate::setup::Needs::Serve)?;
    println!("xtask: serving QuadLab at http://{ADDRESS}:{PORT}/ (Ctrl-C stops)");
    let mut cmd = trunk();
    cmd.args(["serve", "--address", ADDRESS, "--port", &PORT.to_string()]);
    cmd.args(build.trunk_args());
    let status = cmd.status().context("could not start trunk")?;
    if !status.success() {
        bail!("trunk serve failed ({status})");
    }
    Ok(())
}

/// A `trunk` command with the offline-friendly environment of TOOLCHAIN.md.
pub fn trunk() -> Command {
    let mut cmd = Command::new("trunk");
    cmd.current_dir(crate::root())
        .env("TRUNK_SKIP_VERSION_CHECK", "true")
        .env("NO_COLOR", "true");
    cmd
}

/// `trunk build --release` into `dist/`; trunk's log goes to stderr so that
/// `cargo xtask bench` prints only JSON lines on stdout.
pub fn build_release() -> Result<()> {
    let status = trunk()
        .args(["build", "--release"])
        .stdout(std::process::Stdio::from(std::io::stderr()))
        .status()
        .context("could not start trunk")?;
    if !status.success() {
        bail!("trunk build --release failed ({status})");
    }
    Ok(())
}

/// The lesson the serve-watch check edits (restored afterwards).
const WATCHED_LESSON: &str = "lessons/01-frames-and-rotation.md";
/// Its static page in `dist/`, written by the trunk post-build hook.
const WATCHED_PAGE: &str = "/lessons/frames-and-rotation.html";
/// The Lessons page's wasm module, which compiles the lessons in.
const LESSONS_MODULE: &str = "/quadlab-lessons_bg.wasm";
/// How long trunk may take for its first build \[s\] (a cold build on
/// these shared 2-core machines takes 6–15 min), and for the rebuild after
/// the edit.
const WATCH_BUILD_TIMEOUT_S: u64 = 1500;
const WATCH_REBUILD_TIMEOUT_S: u64 = 600;

/// Restores the edited lesson, stops trunk and removes its `dist` on drop,
/// whatever happened.
struct WatchGuard {
    child: std::process::Child,
    lesson: PathBuf,
    original: Option<String>,
    dist: PathBuf,
}

impl Drop for WatchGuard {
    fn drop(&mut self) {
        // Stop trunk first, so the restore does not start another build.
        let _ = self.child.kill();
        let _ = self.child.wait();
        if let Some(original) = &self.original
            && let Err(e) = std::fs::write(&self.lesson, original)
        {
            eprintln!(
                "xtask: could not restore {} ({e}); `git checkout -- {WATCHED_LESSON}` does",
                self.lesson.display()
            );
        }
        let _ = std::fs::remove_dir_all(&self.dist);
    }
}

/// "`cargo xtask serve` serves a lab that keeps up, and rebuilds on a
/// lesson change", checked for real: run `trunk serve` with the arguments
/// of `cargo xtask serve` ([`Build::DEFAULT`], into a temporary `dist`),
/// wait for the first build, check that its Simulator runs at ×1 without
/// "slowed" (`tests/e2e/realtime.mjs`), add a paragraph with a unique
/// marker to a lesson, and wait until the served Lessons module and the
/// lesson's static page contain it. The lesson is restored even when the
/// check fails.
pub fn check_rebuild_on_lesson_change() -> Result<()> {
    let root = crate::root();
    let lesson = root.join(WATCHED_LESSON);
    let original = std::fs::read_to_string(&lesson)
        .with_context(|| format!("reading {}", lesson.display()))?;
    let port = TcpListener::bind((ADDRESS, 0))
        .and_then(|l| l.local_addr())
        .context("finding a free loopback port")?
        .port();
    let dist = std::env::temp_dir().join(format!("quadlab-serve-watch-{}", std::process::id()));
    let child = trunk()
        .args(["serve", "--no-autoreload", "--address", ADDRESS])
        .args(Build::DEFAULT.trunk_args())
        .args(["--port", &port.to_string()])
        .arg("--dist")
        .arg(&dist)
        .stdout(std::process::Stdio::from(std::io::stderr()))
        .spawn()
        .context("could not start trunk serve")?;
    let mut guard = WatchGuard {
        child,
        lesson: lesson.clone(),
        original: None,
        dist,
    };
    let base = format!("{ADDRESS}:{port}");
    println!("xtask: waiting for trunk serve's first build on http://{base}/");
    wait_until(&mut guard, WATCH_BUILD_TIMEOUT_S, || {
        fetch(&base, LESSONS_MODULE).is_some_and(|b| !b.is_empty())
    })
    .context("trunk serve never served the Lessons module")?;
    println!("xtask: first build served; checking that its Simulator keeps up");
    crate::test::node_e2e(
        "realtime.mjs",
        &[std::ffi::OsStr::new(&format!("http://{base}"))],
    )
    .context("the Simulator of the served build does not keep up")?;

    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let marker = format!("Serve-watch probe {nanos}");
    let edited = format!(
        "{}\n\n{marker}: `cargo xtask test` added this paragraph and removes it again.\n",
        original.trim_end()
    );
    guard.original = Some(original);
    std::fs::write(&lesson, edited).with_context(|| format!("editing {}", lesson.display()))?;
    println!("xtask: edited {WATCHED_LESSON}; waiting for the rebuild");
    let started = std::time::Instant::now();
    wait_until(&mut guard, WATCH_REBUILD_TIMEOUT_S, || {
        let has = |path| fetch(&base, path).is_some_and(|b| contains(&b, marker.as_bytes()));
        has(LESSONS_MODULE) && has(WATCHED_PAGE)
    })
    .context("the served app did not pick up the lesson change")?;
    println!(
        "xtask: the lesson change was served after {:.0} s (Lessons module and static page)",
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Poll `done` every 2 s until it holds, trunk exits, or `timeout_s` passes.
fn wait_until(
    guard: &mut WatchGuard,
    timeout_s: u64,
    mut done: impl FnMut() -> bool,
) -> Result<()> {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(timeout_s);
    loop {
        if done() {
            return Ok(());
        }
        if let Some(status) = guard.child.try_wait()? {
            bail!("trunk serve exited ({status})");
        }
        if std::time::Instant::now() > deadline {
            bail!("timed out after {timeout_s} s");
        }
        std::thread::sleep(std::time::Duration::from_secs(2));
    }
}

/// The body of `GET path` from `addr` if the answer is 200, else `None`.
fn fetch(addr: &str, path: &str) -> Option<Vec<u8>> {
    use std::io::Read;
    let mut stream = TcpStream::connect(addr).ok()?;
    stream
        .set_read_timeout(Some(std::time::Duration::from_secs(30)))
        .ok()?;
    write!(stream, "GET {path} HTTP/1.0\r\nHost: {addr}\r\n\r\n").ok()?;
    let mut response = Vec::new();
    stream.read_to_end(&mut response).ok()?;
    let split = response.windows(4).position(|w| w == b"\r\n\r\n")?;
    let head = String::from_utf8_lossy(response.get(..split)?);
    if !head.lines().next()?.contains(" 200 ") {
        return None;
    }
    let body = response.get(split + 4..)?;
    // HTTP/1.0: a plain body (no chunked encoding to split the marker).
    Some(body.to_vec())
}

/// Whether `haystack` contains `needle`.
fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    !needle.is_empty() && haystack.windows(needle.len()).any(|w| w == needle)
}

/// A static file server of `dist/` on a free loopback port, in a thread.
/// Returns the base URL; the server lives until the process exits.
pub fn spawn_static(dir: PathBuf) -> Result<String> {
    spawn_static_with(dir, Isolation::None)
}

/// Whether the static server asks the browser for cross-origin isolation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isolation {
    /// Plain headers, as a student's static host sends them.
    None,
    /// `Cross-Origin-Opener-Policy: same-origin` and
    /// `Cross-Origin-Embedder-Policy: require-corp`: the page is
    /// `crossOriginIsolated`, so Chromium's `performance.now()` and
    /// animation-frame times have 5 µs resolution instead of 100 µs (the
    /// benchmarks' frame intervals; a 16.67 ms vsync interval no longer
    /// reads as 16.8 ms).
    CrossOrigin,
}

/// [`spawn_static`] with the given [`Isolation`] headers.
pub fn spawn_static_with(dir: PathBuf, isolation: Isolation) -> Result<String> {
    let listener = TcpListener::bind((ADDRESS, 0)).context("binding a loopback port")?;
    let port = listener.local_addr()?.port();
    std::thread::spawn(move || {
        for stream in listener.incoming().flatten() {
            let dir = dir.clone();
            std::thread::spawn(move || {
                // A failed request only affects that client.
                let _ = handle(stream, &dir, isolation);
            });
        }
    });
    Ok(format!("http://{ADDRESS}:{port}"))
}

fn handle(mut stream: TcpStream, dir: &Path, isolation: Isolation) -> std::io::Result<()> {
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut request_line = String::new();
    reader.read_line(&mut request_line)?;
    // Drain the headers.
    loop {
        let mut line = String::new();
        if reader.read_line(&mut line)? == 0 || line == "\r\n" || line == "\n" {
            break;
        }
    }
    let path = request_line.split_whitespace().nth(1).unwrap_or("/");
    let path = path.split(['?', '#']).next().unwrap_or("/");
    let rel = path.trim_start_matches('/');
    let file = if rel.is_empty() {
        dir.join("index.html")
    } else if rel.split('/').any(|part| part == "..") {
        return respond(
            &mut stream,
            "403 Forbidden",
            "text/plain",
            b"forbidden",
            isolation,
        );
    } else {
        dir.join(rel)
    };
    match std::fs::read(&file) {
        Ok(body) => respond(&mut stream, "200 OK", mime(&file), &body, isolation),
        Err(_) => respond(
            &mut stream,
            "404 Not Found",
            "text/plain",
            b"not found",
            isolation,
        ),
    }
}

fn respond(
    stream: &mut TcpStream,
    status: &str,
    mime: &str,
    body: &[u8],
    isolation: Isolation,
) -> std::io::Result<()> {
    let isolation = match isolation {
        Isolation::None => "",
        Isolation::CrossOrigin => {
            "Cross-Origin-Opener-Policy: same-origin\r\nCross-Origin-Embedder-Policy: require-corp\r\n"
        }
    };
    write!(
        stream,
        "HTTP/1.1 {status}\r\nContent-Type: {mime}\r\nContent-Length: {}\r\nCache-Control: no-store\r\n{isolation}Connection: close\r\n\r\n",
        body.len()
    )?;
    stream.write_all(body)?;
    stream.flush()
}

/// The MIME type of a served file (wasm must be `application/wasm` for
/// streaming compilation).
pub fn mime(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "wasm" => "application/wasm",
        "json" => "application/json",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "otf" => "font/otf",
        "woff2" => "font/woff2",
        "md" | "txt" | "toml" | "csv" => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn get(base: &str, path: &str) -> String {
        let addr = base.trim_start_matches("http://");
        let mut s = TcpStream::connect(addr).unwrap_or_else(|e| panic!("connect: {e}"));
        write!(s, "GET {path} HTTP/1.1\r\nHost: x\r\n\r\n").unwrap_or_else(|e| panic!("{e}"));
        let mut out = String::new();
        s.read_to_string(&mut out).unwrap_or_else(|e| panic!("{e}"));
        out
    }

    #[test]
    fn serve_flags_pick_the_build() {
        let args = |a: &[&str]| a.iter().map(|s| (*s).to_owned()).collect::<Vec<_>>();
        assert_eq!(Build::from_args(&args(&[])), Build::DEFAULT);
        assert_eq!(Build::from_args(&args(&["--release"])), Build::Release);
        assert_eq!(Build::from_args(&args(&["--dev"])), Build::Serve);
        assert_eq!(Build::Serve.trunk_args(), ["--cargo-profile", "serve"]);
    }

    #[test]
    fn serves_files_with_their_type_and_refuses_to_leave_the_folder() {
        let dir = std::env::temp_dir().join(format!("quadlab-serve-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(dir.join("index.html"), "<p>hi</p>").unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(dir.join("a.wasm"), [0u8, 97, 115, 109]).unwrap_or_else(|e| panic!("{e}"));
        let base = spawn_static(dir.clone()).unwrap_or_else(|e| panic!("{e}"));
        let index = get(&base, "/#/sim");
        assert!(index.starts_with("HTTP/1.1 200"), "{index}");
        assert!(
            index.contains("text/html") && index.ends_with("<p>hi</p>"),
            "{index}"
        );
        assert!(get(&base, "/a.wasm").contains("Content-Type: application/wasm"));
        assert!(get(&base, "/missing.js").starts_with("HTTP/1.1 404"));
        assert!(get(&base, "/../Cargo.toml").starts_with("HTTP/1.1 403"));
        assert!(!index.contains("Cross-Origin"), "{index}");
        let isolated =
            spawn_static_with(dir, Isolation::CrossOrigin).unwrap_or_else(|e| panic!("{e}"));
        let index = get(&isolated, "/");
        assert!(
            index.contains("Cross-Origin-Opener-Policy: same-origin\r\n")
                && index.contains("Cross-Origin-Embedder-Policy: require-corp\r\n")
                && index.ends_with("<p>hi</p>"),
            "{index}"
        );
    }
}
