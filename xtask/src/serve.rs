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

/// Set up, then run `trunk serve` (rebuilding on change) until interrupted.
pub fn serve(release: bool) -> Result<()> {
    crate::setup::ensure(crate::setup::Needs::Serve)?;
    println!("xtask: serving QuadLab at http://{ADDRESS}:{PORT}/ (Ctrl-C stops)");
    let mut cmd = trunk();
    cmd.args(["serve", "--address", ADDRESS, "--port", &PORT.to_string()]);
    if release {
        cmd.arg("--release");
    }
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

/// A static file server of `dist/` on a free loopback port, in a thread.
/// Returns the base URL; the server lives until the process exits.
pub fn spawn_static(dir: PathBuf) -> Result<String> {
    let listener = TcpListener::bind((ADDRESS, 0)).context("binding a loopback port")?;
    let port = listener.local_addr()?.port();
    std::thread::spawn(move || {
        for stream in listener.incoming().flatten() {
            let dir = dir.clone();
            std::thread::spawn(move || {
                // A failed request only affects that client.
                let _ = handle(stream, &dir);
            });
        }
    });
    Ok(format!("http://{ADDRESS}:{port}"))
}

fn handle(mut stream: TcpStream, dir: &Path) -> std::io::Result<()> {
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
        return respond(&mut stream, "403 Forbidden", "text/plain", b"forbidden");
    } else {
        dir.join(rel)
    };
    match std::fs::read(&file) {
        Ok(body) => respond(&mut stream, "200 OK", mime(&file), &body),
        Err(_) => respond(&mut stream, "404 Not Found", "text/plain", b"not found"),
    }
}

fn respond(stream: &mut TcpStream, status: &str, mime: &str, body: &[u8]) -> std::io::Result<()> {
    write!(
        stream,
        "HTTP/1.1 {status}\r\nContent-Type: {mime}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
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
    fn serves_files_with_their_type_and_refuses_to_leave_the_folder() {
        let dir = std::env::temp_dir().join(format!("quadlab-serve-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(dir.join("index.html"), "<p>hi</p>").unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(dir.join("a.wasm"), [0u8, 97, 115, 109]).unwrap_or_else(|e| panic!("{e}"));
        let base = spawn_static(dir).unwrap_or_else(|e| panic!("{e}"));
        let index = get(&base, "/#/sim");
        assert!(index.starts_with("HTTP/1.1 200"), "{index}");
        assert!(
            index.contains("text/html") && index.ends_with("<p>hi</p>"),
            "{index}"
        );
        assert!(get(&base, "/a.wasm").contains("Content-Type: application/wasm"));
        assert!(get(&base, "/missing.js").starts_with("HTTP/1.1 404"));
        assert!(get(&base, "/../Cargo.toml").starts_with("HTTP/1.1 403"));
    }
}
