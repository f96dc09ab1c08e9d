//! `cargo xtask dist [--lessons DIR] [--out DIR] [--base-path /course/]`:
//! the whole lab as one folder for any static host, with an instructor's own
//! lessons, working from a sub-path and offline after the first visit.
//!
//! The steps: check the lessons (`quadlab lessons check`; a broken lesson
//! stops here with `file:line:col` and nothing is written), build the
//! release app with trunk into a staging folder (the Lessons module reads
//! the lessons through `QUADLAB_LESSONS_DIR`, see `web/lessons/build.rs`;
//! the printable pages come from the same folder, see `Trunk.toml`), add
//! the service worker (`web/sw/`) with a cache named after a hash of every
//! file, and a `README.txt`; only then replace `--out` with the result.

use anyhow::{Context, Result, bail};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The service worker, with `__QUADLAB_VERSION__` and `__QUADLAB_FILES__`
/// to fill in.
const SW_TEMPLATE: &str = include_str!("../../web/sw/sw.js");
/// The page's side: registration, the update offer, the offline note.
const REGISTER_JS: &str = include_str!("../../web/sw/register.js");
/// The first line of the `README.txt` written into every site: how an
/// earlier site is recognised before `--out` is replaced.
const README_FIRST_LINE: &str = "QuadLab, built by `cargo xtask dist`.";
/// The meta element that tells the page its version.
const VERSION_META: &str = "<meta name=\"quadlab-version\" content=\"";

/// What `cargo xtask dist` was asked for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Options {
    /// The lessons folder (default `lessons/`).
    pub lessons: PathBuf,
    /// Where the site goes (default `target/site`).
    pub out: PathBuf,
    /// The URL path the site is served under: `./` (relative, any
    /// folder) or an absolute path such as `/course/`.
    pub base_path: String,
}

/// Parse `--lessons DIR --out DIR --base-path PATH`.
pub fn parse(args: &[String]) -> Result<Options> {
    let mut opts = Options {
        lessons: PathBuf::from("lessons"),
        out: crate::root().join("target/site"),
        base_path: "./".to_owned(),
    };
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let mut value = || {
            it.next()
                .cloned()
                .with_context(|| format!("{arg} needs a value"))
        };
        match arg.as_str() {
            "--lessons" => opts.lessons = PathBuf::from(value()?),
            "--out" => opts.out = PathBuf::from(value()?),
            "--base-path" => opts.base_path = base_path(&value()?)?,
            other => bail!(
                "unknown argument '{other}'\nusage: cargo xtask dist [--lessons DIR] [--out DIR] [--base-path /course/]"
            ),
        }
    }
    Ok(opts)
}

/// A valid base path: `./`, or `/`-started, ending in `/` (added if
/// missing), of URL-safe characters only (it is written into the page).
pub fn base_path(path: &str) -> Result<String> {
    let ok = path
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || "-._~/".contains(c));
    if !ok || path.contains("..") || path.contains("//") {
        bail!(
            "--base-path '{path}': use a URL path of letters, digits and - . _ ~ / \
             such as /course/ or ~user/course/ (as /~user/course/)"
        );
    }
    if path == "./" || path == "." || path.is_empty() {
        return Ok("./".to_owned());
    }
    if !path.starts_with('/') {
        bail!("--base-path '{path}' must start with / (or be ./ for relative addresses)");
    }
    Ok(if path.ends_with('/') {
        path.to_owned()
    } else {
        format!("{path}/")
    })
}

/// Entry point of `cargo xtask dist`.
pub fn main(args: &[String]) -> Result<()> {
    let opts = parse(args)?;
    crate::setup::ensure(crate::setup::Needs::Serve)?;
    let started = std::time::Instant::now();
    let out = build(&opts)?;
    println!(
        "xtask: the site is in {} ({}); upload that folder's contents (README.txt says how)",
        out.display(),
        crate::setup::human(started.elapsed().as_secs_f64())
    );
    Ok(())
}

/// Check, build, add the service worker, and replace `opts.out`; returns
/// the site's folder.
pub fn build(opts: &Options) -> Result<PathBuf> {
    let cwd = std::env::current_dir().context("reading the current folder")?;
    let lessons = cwd.join(&opts.lessons);
    let lessons = lessons
        .canonicalize()
        .with_context(|| format!("the lessons folder {} is not there", lessons.display()))?;
    let out = cwd.join(&opts.out);
    // Refuse a folder that is neither empty nor an earlier site before any
    // work, and never delete it later.
    check_replaceable(&out)?;

    println!("xtask: checking the lessons in {}", lessons.display());
    let check =
        std::process::Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
            .current_dir(crate::root())
            .args(["run", "-q", "-p", "quadlab-cli", "--", "lessons", "check"])
            .arg(&lessons)
            .output()
            .context("could not run `quadlab lessons check`")?;
    let report = format!(
        "{}{}",
        String::from_utf8_lossy(&check.stdout),
        String::from_utf8_lossy(&check.stderr)
    );
    if !check.status.success() {
        bail!(
            "the lessons have problems; nothing was written to {}:\n{}",
            out.display(),
            report.trim_end()
        );
    }
    print!("{report}");

    let staging = crate::root().join(format!("target/dist-staging-{}", std::process::id()));
    let _cleanup = RemoveOnDrop(staging.clone());
    let _ = std::fs::remove_dir_all(&staging);
    println!(
        "xtask: building the release site for {} (base path {})",
        lessons.display(),
        opts.base_path
    );
    let status = crate::serve::trunk()
        .args(["build", "--release", "--public-url", &opts.base_path])
        .arg("--dist")
        .arg(&staging)
        .env("QUADLAB_LESSONS_DIR", &lessons)
        .status()
        .context("could not start trunk")?;
    if !status.success() {
        bail!(
            "trunk build --release failed ({status}); nothing was written to {}",
            out.display()
        );
    }
    let version = add_service_worker(&staging)?;
    std::fs::write(
        staging.join("README.txt"),
        readme(&opts.base_path, &version),
    )
    .context("writing README.txt")?;
    replace_dir(&staging, &out)?;
    println!("xtask: site version {version}");
    Ok(out)
}

/// Removes a folder when dropped (the staging folder, whatever happened).
struct RemoveOnDrop(PathBuf);

impl Drop for RemoveOnDrop {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// `out` may be replaced: missing, empty, or an earlier site (its
/// `README.txt` starts with [`README_FIRST_LINE`]).
fn check_replaceable(out: &Path) -> Result<()> {
    let Ok(mut entries) = std::fs::read_dir(out) else {
        if out.exists() {
            bail!("--out {} is not a folder", out.display());
        }
        return Ok(());
    };
    if entries.next().is_none() {
        return Ok(());
    }
    let readme = std::fs::read_to_string(out.join("README.txt")).unwrap_or_default();
    if readme.starts_with(README_FIRST_LINE) {
        return Ok(());
    }
    bail!(
        "--out {} holds files that are not an earlier QuadLab site; choose an empty or new folder",
        out.display()
    )
}

/// Replace `out` with `staging` (a rename where both are on one file
/// system, else a copy).
fn replace_dir(staging: &Path, out: &Path) -> Result<()> {
    if out.exists() {
        std::fs::remove_dir_all(out).with_context(|| format!("removing {}", out.display()))?;
    }
    if let Some(parent) = out.parent() {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    if std::fs::rename(staging, out).is_ok() {
        return Ok(());
    }
    copy_dir(staging, out)
}

fn copy_dir(from: &Path, to: &Path) -> Result<()> {
    std::fs::create_dir_all(to).with_context(|| format!("creating {}", to.display()))?;
    for entry in std::fs::read_dir(from).with_context(|| format!("reading {}", from.display()))? {
        let entry = entry?;
        let target = to.join(entry.file_name());
        if entry.file_type()?.is_dir() {
            copy_dir(&entry.path(), &target)?;
        } else {
            std::fs::copy(entry.path(), &target)
                .with_context(|| format!("writing {}", target.display()))?;
        }
    }
    Ok(())
}

/// Every file under `dir`, as `/`-separated paths relative to it, sorted.
fn files(dir: &Path) -> Result<Vec<String>> {
    fn walk(dir: &Path, prefix: &str, out: &mut Vec<String>) -> Result<()> {
        for entry in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
            let entry = entry?;
            let name = entry.file_name().to_string_lossy().into_owned();
            let rel = format!("{prefix}{name}");
            if entry.file_type()?.is_dir() {
                walk(&entry.path(), &format!("{rel}/"), out)?;
            } else {
                out.push(rel);
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, "", &mut out)?;
    out.sort();
    Ok(out)
}

/// The site's version: the first 12 hex digits of a SHA-256 over every
/// file's path and bytes.
fn version_of(dir: &Path, files: &[String]) -> Result<String> {
    let mut hash = Sha256::new();
    for file in files {
        let bytes = std::fs::read(dir.join(file)).with_context(|| format!("reading {file}"))?;
        hash.update(file.as_bytes());
        hash.update([0]);
        hash.update((bytes.len() as u64).to_le_bytes());
        hash.update(&bytes);
    }
    let digest = hash.finalize();
    Ok(hex(&digest[..6]))
}

/// Write `sw-register.js` and `sw.js` into the built `site`, and the
/// version and the registration script into its `index.html`; returns
/// the version.
pub fn add_service_worker(site: &Path) -> Result<String> {
    std::fs::write(site.join("sw-register.js"), REGISTER_JS).context("writing sw-register.js")?;
    let mut listed = files(site)?;
    listed.retain(|f| f != "sw.js" && f != "README.txt");
    // index.html is hashed as trunk wrote it, before the version goes in.
    let version = version_of(site, &listed)?;
    let index_path = site.join("index.html");
    let index = std::fs::read_to_string(&index_path).context("reading the built index.html")?;
    std::fs::write(&index_path, with_version(&index, &version)?).context("writing index.html")?;
    // Each file's SHA-256 as the site now holds it (index.html with its
    // version): the worker installs only these bytes.
    let hashed = listed
        .into_iter()
        .map(|f| {
            let bytes = std::fs::read(site.join(&f)).with_context(|| format!("reading {f}"))?;
            Ok((f, hex(&Sha256::digest(&bytes))))
        })
        .collect::<Result<Vec<_>>>()?;
    std::fs::write(site.join("sw.js"), service_worker(&version, &hashed))
        .context("writing sw.js")?;
    Ok(version)
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// `index.html` with the version meta element and the registration
/// script at the end of `<head>` (an external script: the policy of
/// `xtask/src/csp.rs` allows the site's own files).
fn with_version(index: &str, version: &str) -> Result<String> {
    let head_end = index
        .find("</head>")
        .context("the built index.html has no </head>")?;
    let mut out = index.to_owned();
    out.insert_str(
        head_end,
        &format!("{VERSION_META}{version}\"><script src=\"sw-register.js\" defer></script>"),
    );
    Ok(out)
}

/// The service worker for `version`, precaching `files` (paths relative
/// to the site's folder, each with its SHA-256 in hex).
fn service_worker(version: &str, files: &[(String, String)]) -> String {
    let list: Vec<String> = files
        .iter()
        .map(|(f, sha)| serde_json::json!([format!("./{f}"), sha]).to_string())
        .collect();
    SW_TEMPLATE.replace("__QUADLAB_VERSION__", version).replace(
        "__QUADLAB_FILES__",
        &format!("[\n  {},\n]", list.join(",\n  ")),
    )
}

/// The site's `README.txt`.
fn readme(base_path: &str, version: &str) -> String {
    let served = if base_path == "./" {
        "Its addresses are relative, so it works from any folder of any static \
         web host (GitHub Pages' /<repo>/, a university's ~user/course/)."
            .to_owned()
    } else {
        format!(
            "It was built for the address path {base_path}: serve this folder so that \
             its index.html is at {base_path}index.html (build again with \
             `--base-path ./` for relative addresses that work from any folder)."
        )
    };
    format!(
        "{README_FIRST_LINE}\n\
         Version {version}.\n\n\
         Upload everything in this folder, as it is, to a static web host.\n\
         {served}\n\n\
         - Students open the folder's address (index.html). Links to a lesson\n  \
           (#/lessons/<slug>) or to a simulator set-up (#/sim?...) work directly.\n\
         - After the first visit the lab works offline: a service worker keeps\n  \
           this version in the browser. It needs https (or localhost).\n\
         - Publishing a new build: replace the folder's contents. Open pages offer\n  \
           \"A new version is available - reload\" and switch over together.\n\
         - lessons/index.html: the lessons as printable pages, without JavaScript.\n\
         - The Device page's USB serial link (WebSerial) needs Chrome or Edge over\n  \
           https or localhost; its virtual quadcopter works anywhere.\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| (*s).to_owned()).collect()
    }

    #[test]
    fn arguments_and_base_paths() {
        let o = parse(&args(&[
            "--lessons",
            "course",
            "--out",
            "/tmp/x",
            "--base-path",
            "/course",
        ]))
        .unwrap();
        assert_eq!(o.lessons, PathBuf::from("course"));
        assert_eq!(o.out, PathBuf::from("/tmp/x"));
        assert_eq!(o.base_path, "/course/");
        assert_eq!(parse(&[]).unwrap().base_path, "./");
        assert_eq!(base_path("/~user/course/").unwrap(), "/~user/course/");
        for bad in ["course/", "/a\"b/", "/a/../b/", "/a b/", "//evil.example/"] {
            assert!(base_path(bad).is_err(), "{bad} accepted");
        }
        assert!(parse(&args(&["--out"])).is_err());
        assert!(parse(&args(&["--bogus"])).is_err());
    }

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("quadlab-dist-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("lessons")).unwrap();
        dir
    }

    #[test]
    fn the_service_worker_lists_every_file_and_the_version_follows_the_content() {
        let site = temp("sw");
        std::fs::write(
            site.join("index.html"),
            "<html><head><title>t</title></head><body></body></html>",
        )
        .unwrap();
        std::fs::write(site.join("lessons/a.html"), "lesson A").unwrap();
        let v1 = add_service_worker(&site).unwrap();
        let sw = std::fs::read_to_string(site.join("sw.js")).unwrap();
        assert!(
            sw.contains(&format!("quadlab-{v1}")) || sw.contains(&v1),
            "{sw}"
        );
        for f in [
            "\"./index.html\"",
            "\"./lessons/a.html\"",
            "\"./sw-register.js\"",
        ] {
            assert!(sw.contains(f), "{f} not precached");
        }
        assert!(!sw.contains("__QUADLAB_"), "placeholder left");
        let index = std::fs::read_to_string(site.join("index.html")).unwrap();
        assert!(index.contains(&format!("{VERSION_META}{v1}\">")), "{index}");
        assert!(index.contains("<script src=\"sw-register.js\" defer></script></head>"));
        // Each file with the SHA-256 of the bytes the site holds (index.html
        // with its version in), which the worker checks before keeping it.
        for f in ["index.html", "lessons/a.html", "sw-register.js"] {
            let sha = hex(&Sha256::digest(std::fs::read(site.join(f)).unwrap()));
            assert!(sw.contains(&format!("[\"./{f}\",\"{sha}\"]")), "{f}: {sw}");
        }
        assert!(!sw.contains("\"./sw.js\""), "the worker lists itself");

        // The same content gives the same version; a changed lesson another.
        let again = temp("sw2");
        std::fs::write(
            again.join("index.html"),
            "<html><head><title>t</title></head><body></body></html>",
        )
        .unwrap();
        std::fs::write(again.join("lessons/a.html"), "lesson A").unwrap();
        assert_eq!(add_service_worker(&again).unwrap(), v1);
        let changed = temp("sw3");
        std::fs::write(
            changed.join("index.html"),
            "<html><head><title>t</title></head><body></body></html>",
        )
        .unwrap();
        std::fs::write(changed.join("lessons/a.html"), "lesson A, changed").unwrap();
        assert_ne!(add_service_worker(&changed).unwrap(), v1);
        for d in [site, again, changed] {
            let _ = std::fs::remove_dir_all(d);
        }
    }

    #[test]
    fn only_an_empty_folder_or_an_earlier_site_is_replaced() {
        let dir = temp("out");
        assert!(check_replaceable(&dir.join("new")).is_ok());
        std::fs::create_dir_all(dir.join("empty")).unwrap();
        assert!(check_replaceable(&dir.join("empty")).is_ok());
        // `dir` holds `lessons/` and nothing saying it is a site.
        let err = check_replaceable(&dir).unwrap_err().to_string();
        assert!(err.contains("not an earlier QuadLab site"), "{err}");
        std::fs::write(dir.join("README.txt"), readme("./", "abc")).unwrap();
        assert!(check_replaceable(&dir).is_ok());
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn the_readme_says_how_to_upload_and_names_the_base_path() {
        let r = readme("/course/", "0123456789ab");
        assert!(r.starts_with(README_FIRST_LINE));
        assert!(r.contains("/course/index.html") && r.contains("0123456789ab"));
        assert!(readme("./", "v").contains("any folder"));
    }
}
