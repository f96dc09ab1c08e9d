//! A content-addressed cache in front of `wasm-opt` (binaryen).
//!
//! Every release build (`cargo xtask serve`, `dist`, `bench`, the `e2e`,
//! `dist` and `serve-watch` test stages) runs trunk, and trunk runs
//! `wasm-opt -O3` on each of the three wasm modules, whether or not the
//! module changed: after a lesson edit only the Lessons module is new, yet
//! the main module (the biggest) was optimised again, and the test stages
//! optimised the same bytes four times. The set-up puts a `wasm-opt` in
//! front of binaryen's on trunk's `PATH` ([`ensure_wrapper`]); it runs
//! `cargo xtask wasm-opt ARGS…` ([`main`]), which looks the input up by the
//! SHA-256 of its bytes, the arguments (not the paths) and the identity of
//! the real binary, and copies a cached result instead of optimising again.
//! Anything that is not an optimisation (`--version`, a missing input) goes
//! to the real binary unchanged.

use anyhow::{Context, Result, bail};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::process::Command;

/// At most this many optimised modules are kept (about 3 MB each); the
/// least recently used go first.
const MAX_ENTRIES: usize = 12;

/// The cache's folder, with the wrapper in `bin/`.
pub fn dir() -> PathBuf {
    crate::root().join("target/wasm-opt-cache")
}

/// binaryen's own `wasm-opt`, from the set-up's npm install.
fn real_binary() -> PathBuf {
    crate::root().join("tools/node_modules/.bin/wasm-opt")
}

/// Writes `target/wasm-opt-cache/bin/wasm-opt` (a two-line shell script
/// that runs this xtask binary's `wasm-opt` verb) if it is missing or names
/// another binary, and returns its folder for the front of `PATH`.
pub fn ensure_wrapper() -> Result<PathBuf> {
    let exe = std::env::current_exe().context("finding the xtask binary")?;
    let bin = dir().join("bin");
    let script = bin.join("wasm-opt");
    let text = wrapper_script(&exe);
    if std::fs::read_to_string(&script).ok().as_deref() != Some(text.as_str()) {
        std::fs::create_dir_all(&bin).with_context(|| format!("creating {}", bin.display()))?;
        let tmp = bin.join(format!(".wasm-opt.{}", std::process::id()));
        std::fs::write(&tmp, &text).with_context(|| format!("writing {}", tmp.display()))?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&tmp, std::fs::Permissions::from_mode(0o755))?;
        }
        std::fs::rename(&tmp, &script).with_context(|| format!("writing {}", script.display()))?;
    }
    Ok(bin)
}

fn wrapper_script(exe: &Path) -> String {
    let quoted = exe.display().to_string().replace('\'', r"'\''");
    format!(
        "#!/bin/sh\n# QuadLab's wasm-opt cache (xtask/src/wasm_opt.rs); written by the set-up.\nexec '{quoted}' wasm-opt \"$@\"\n"
    )
}

/// One `wasm-opt` call as trunk makes it: `--output=OUT`, the options, the
/// input module.
#[derive(Debug, PartialEq)]
struct Call {
    input: PathBuf,
    output: PathBuf,
    /// Every argument but the two paths, in order.
    options: Vec<String>,
}

/// The call's paths and options, or `None` for anything that is not one
/// optimisation of one module (which then goes to binaryen unchanged).
fn parse(args: &[String]) -> Option<Call> {
    let mut input = None;
    let mut output = None;
    let mut options = Vec::new();
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        if let Some(path) = arg.strip_prefix("--output=") {
            output = Some(PathBuf::from(path));
        } else if arg == "-o" || arg == "--output" {
            output = Some(PathBuf::from(it.next()?));
        } else if arg.starts_with('-') {
            options.push(arg.clone());
        } else if input.replace(PathBuf::from(arg)).is_some() {
            return None;
        }
    }
    Some(Call {
        input: input?,
        output: output?,
        options,
    })
}

/// The cache key: the real binary (path, size, modification time), the
/// options, the input's bytes.
fn key(real: &Path, options: &[String], input: &[u8]) -> String {
    let mut hash = Sha256::new();
    hash.update(real.display().to_string().as_bytes());
    if let Ok(meta) = std::fs::metadata(real) {
        hash.update(meta.len().to_le_bytes());
        if let Ok(Ok(since)) = meta
            .modified()
            .map(|m| m.duration_since(std::time::UNIX_EPOCH))
        {
            hash.update(since.as_nanos().to_le_bytes());
        }
    }
    for option in options {
        hash.update([0]);
        hash.update(option.as_bytes());
    }
    hash.update([1]);
    hash.update(input);
    hash.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// `cargo xtask wasm-opt ARGS…`: binaryen's `wasm-opt` with the cache.
pub fn main(args: &[String]) -> Result<()> {
    run(&real_binary(), &dir(), args)
}

fn run(real: &Path, cache: &Path, args: &[String]) -> Result<()> {
    let passthrough = || -> Result<()> {
        let status = Command::new(real)
            .args(args)
            .status()
            .with_context(|| format!("could not run {}", real.display()))?;
        if !status.success() {
            bail!("wasm-opt failed ({status})");
        }
        Ok(())
    };
    let Some(call) = parse(args) else {
        return passthrough();
    };
    let Ok(bytes) = std::fs::read(&call.input) else {
        return passthrough();
    };
    let entry = cache.join(format!("{}.wasm", key(real, &call.options, &bytes)));
    if std::fs::copy(&entry, &call.output).is_ok() {
        // Mark it used, for the eviction below.
        if let Ok(file) = std::fs::File::options().append(true).open(&entry) {
            let _ = file.set_modified(std::time::SystemTime::now());
        }
        eprintln!(
            "xtask: wasm-opt: {} unchanged, the cached optimised module is used",
            call.input.display()
        );
        return Ok(());
    }
    passthrough()?;
    std::fs::create_dir_all(cache)?;
    // Parallel calls (trunk optimises the modules at once) each write their
    // own temporary file; the rename makes an entry appear whole.
    let tmp = cache.join(format!(".partial.{}", std::process::id()));
    std::fs::copy(&call.output, &tmp)
        .and_then(|_| std::fs::rename(&tmp, &entry))
        .with_context(|| format!("caching {}", entry.display()))?;
    evict(cache, MAX_ENTRIES);
    Ok(())
}

/// Keeps the `keep` most recently used entries.
fn evict(cache: &Path, keep: usize) {
    let Ok(read) = std::fs::read_dir(cache) else {
        return;
    };
    let mut entries: Vec<(std::time::SystemTime, PathBuf)> = read
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "wasm"))
        .filter_map(|p| Some((std::fs::metadata(&p).ok()?.modified().ok()?, p)))
        .collect();
    entries.sort();
    let extra = entries.len().saturating_sub(keep);
    for (_, path) in entries.into_iter().take(extra) {
        let _ = std::fs::remove_file(path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|a| a.to_string()).collect()
    }

    #[test]
    fn trunk_calls_parse_and_others_pass_through() {
        let call = parse(&s(&[
            "--output=/t/out.wasm",
            "-O3",
            "/s/in_bg.wasm",
            "--enable-simd",
        ]))
        .expect("trunk's call shape");
        assert_eq!(call.input, PathBuf::from("/s/in_bg.wasm"));
        assert_eq!(call.output, PathBuf::from("/t/out.wasm"));
        assert_eq!(call.options, s(&["-O3", "--enable-simd"]));
        assert_eq!(parse(&s(&["--version"])), None);
        assert_eq!(parse(&s(&["-O3", "a.wasm", "b.wasm", "-o", "c"])), None);
    }

    #[test]
    fn the_key_follows_the_bytes_and_the_options_not_the_paths() {
        let real = Path::new("/nonexistent/wasm-opt");
        let a = key(real, &s(&["-O3"]), b"module");
        assert_eq!(a, key(real, &s(&["-O3"]), b"module"));
        assert_ne!(a, key(real, &s(&["-Oz"]), b"module"));
        assert_ne!(a, key(real, &s(&["-O3"]), b"module2"));
        assert_ne!(
            a,
            key(Path::new("/other/wasm-opt"), &s(&["-O3"]), b"module")
        );
    }

    /// With a stand-in `wasm-opt` that appends to a log and copies its
    /// input: the second call with the same bytes is served from the cache
    /// (the stand-in runs once), a changed module runs it again.
    #[cfg(unix)]
    #[test]
    fn a_second_identical_call_is_served_from_the_cache() {
        use std::os::unix::fs::PermissionsExt;
        let work = std::env::temp_dir().join(format!("quadlab-wasm-opt-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&work);
        std::fs::create_dir_all(&work).expect("temp dir");
        let log = work.join("log");
        let real = work.join("fake-wasm-opt");
        std::fs::write(
            &real,
            format!(
                "#!/bin/sh\necho run >> '{}'\nfor a; do case $a in --output=*) out=${{a#--output=}};; -*) ;; *) in=$a;; esac; done\n[ -n \"$out\" ] || exit 0\ncat \"$in\" \"$in\" > \"$out\"\n",
                log.display()
            ),
        )
        .expect("fake");
        std::fs::set_permissions(&real, std::fs::Permissions::from_mode(0o755)).expect("chmod");
        let cache = work.join("cache");
        let input = work.join("in.wasm");
        let output = work.join("out.wasm");
        let args = || {
            s(&[
                &format!("--output={}", output.display()),
                "-O3",
                &input.display().to_string(),
            ])
        };
        let runs = || {
            std::fs::read_to_string(&log)
                .unwrap_or_default()
                .lines()
                .count()
        };

        std::fs::write(&input, b"ab").expect("input");
        run(&real, &cache, &args()).expect("first call");
        assert_eq!(std::fs::read(&output).expect("out"), b"abab");
        assert_eq!(runs(), 1);

        std::fs::remove_file(&output).expect("rm");
        run(&real, &cache, &args()).expect("second call");
        assert_eq!(std::fs::read(&output).expect("out"), b"abab");
        assert_eq!(runs(), 1, "the second call ran wasm-opt again");

        std::fs::write(&input, b"cd").expect("input");
        run(&real, &cache, &args()).expect("changed module");
        assert_eq!(std::fs::read(&output).expect("out"), b"cdcd");
        assert_eq!(runs(), 2);

        run(&real, &cache, &s(&["--version"])).expect("pass-through");
        assert_eq!(runs(), 3);
        let _ = std::fs::remove_dir_all(&work);
    }

    #[test]
    fn eviction_keeps_the_most_recent() {
        let work =
            std::env::temp_dir().join(format!("quadlab-wasm-opt-evict-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&work);
        std::fs::create_dir_all(&work).expect("temp dir");
        let t0 = std::time::SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(1_000_000);
        for i in 0..5u64 {
            let p = work.join(format!("{i}.wasm"));
            std::fs::write(&p, b"x").expect("entry");
            let f = std::fs::File::options()
                .append(true)
                .open(&p)
                .expect("open");
            f.set_modified(t0 + std::time::Duration::from_secs(i))
                .expect("mtime");
        }
        evict(&work, 2);
        let mut left: Vec<String> = std::fs::read_dir(&work)
            .expect("dir")
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, ["3.wasm", "4.wasm"]);
        let _ = std::fs::remove_dir_all(&work);
    }
}
