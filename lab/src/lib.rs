//! QuadLab's lab layer: what the `quadlab` command and the browser app share
//! above `quadlab-core`.
//!
//! One scenario pipeline, each stage depending only on those before it:
//!
//! - [`scenario`]: scenario files (`docs/scenarios.md`): the text with spans
//!   and its TOML tables ([`scenario::parse`]), validated into a
//!   [`scenario::Scenario`] with its closed-loop settings;
//! - [`run`]: one stepping [`run::Run`] of a scenario, open or closed loop,
//!   with its diagnostics;
//! - [`csv`]: the run's CSV, one header per kind of run and one row writer
//!   (the browser's export is byte-for-byte `quadlab simulate`);
//! - [`setup`]: the simulator page's whole set-up, its permalink and the
//!   scenario file it runs;
//! - [`session`]: one live run of a set-up, stepped by the caller, with its
//!   CSV, a compared model in lockstep, pushes and reference nudges;
//! - [`plot`]: the live plots' ring buffer and min/max decimation;
//! - [`lessons`]: the lesson format (`lessons/README.md`): parse, check,
//!   render to HTML with MathML;
//! - [`sweep`]: batch runs of a scenario over a grid or Monte-Carlo draws
//!   of its keys, one summary row per run (`quadlab sweep`);
//! - [`virtual_quad`]: the virtual quadcopter, the core vehicle program on a
//!   simulated rig or free vehicle, bytes in and out (the Device page, `quadlab sitl`);
//! - `mavlink` (feature `mavlink`, which the CLI turns on): the MAVLink
//!   bridge, translating between a ground station's MAVLink and the lab
//!   protocol at the edge (`docs/mavlink.md`);
//! - [`error`]: the error types ([`error::ScenarioError`] names key and line).
//!
//! Everything here is `std` but platform-free: no file system except
//! [`read`], a scenario's `actuator.thrust_csv` and [`lessons::check_dir`],
//! which the browser never calls. Nothing here prints: diagnostics are
//! values ([`run::Diagnostics`]) the CLI prints.

use std::path::Path;

pub mod csv;
pub mod error;
pub mod lessons;
#[cfg(feature = "mavlink")]
pub mod mavlink;
pub mod num;
pub mod plot;
pub mod run;
pub mod scenario;
pub mod session;
pub mod setup;
pub mod sweep;
pub mod virtual_quad;

/// The largest scenario, vehicle, DH-table or lesson file read \[bytes\]
/// (1 MiB; the largest shipped one is 16 KB): a bigger one is refused before
/// it is parsed.
pub const MAX_TEXT_FILE_BYTES: u64 = 1 << 20;

/// The largest CSV read \[bytes\] (64 MiB: a 10-minute recording at 1 kHz
/// is about 40 MB).
pub const MAX_CSV_BYTES: u64 = 64 << 20;

/// Reads a scenario, vehicle, DH-table or lesson file (at most
/// [`MAX_TEXT_FILE_BYTES`]), naming it in the error.
pub fn read(path: &Path) -> Result<String, error::ReadError> {
    read_limited(path, MAX_TEXT_FILE_BYTES).map_err(|source| error::ReadError {
        path: path.display().to_string(),
        source,
    })
}

/// Reads a CSV file (at most [`MAX_CSV_BYTES`]), naming it in the error.
pub fn read_csv(path: &Path) -> Result<String, error::ReadError> {
    read_limited(path, MAX_CSV_BYTES).map_err(|source| error::ReadError {
        path: path.display().to_string(),
        source,
    })
}

/// Reads a regular file of at most `limit` bytes as UTF-8 text. A device,
/// pipe or folder (`/dev/zero`, `/dev/urandom`) is refused before reading,
/// and a file that grows past the limit while being read is refused too, so
/// the memory used is bounded by `limit` whatever the path names.
pub fn read_limited(path: &Path, limit: u64) -> std::io::Result<String> {
    use std::io::{Error, ErrorKind, Read};
    let file = std::fs::File::open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            "not a regular file (a device, pipe or folder)",
        ));
    }
    let too_big = |size: u64| {
        Error::new(
            ErrorKind::InvalidData,
            format!(
                "the file is {} bytes, above the limit of {limit} bytes",
                if size > limit {
                    size.to_string()
                } else {
                    format!("over {limit}")
                }
            ),
        )
    };
    if meta.len() > limit {
        return Err(too_big(meta.len()));
    }
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_big(0));
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let before = &e.as_bytes()[..at];
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        let col = before.iter().rev().take_while(|&&b| b != b'\n').count() + 1;
        Error::new(
            ErrorKind::InvalidData,
            format!("not UTF-8 text: invalid byte at line {line}, column {col} (byte {at})"),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_14_4_read_limited_refuses_devices_big_files_and_bad_utf8_with_a_position() {
        let e = read_limited(Path::new("/dev/zero"), 10).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let dir = std::env::temp_dir().join(format!("quadlab-lab-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let big = dir.join("big.txt");
        std::fs::write(&big, "x".repeat(11)).unwrap();
        let e = read_limited(&big, 10).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the file is 11 bytes, above the limit of 10 bytes"
        );
        let bad = dir.join("bad.txt");
        std::fs::write(&bad, b"ok\nab\xffc").unwrap();
        let e = read_limited(&bad, 100).unwrap_err();
        assert!(e.to_string().contains("line 2, column 3 (byte 5)"), "{e}");
        let good = dir.join("good.txt");
        std::fs::write(&good, "0123456789").unwrap();
        assert_eq!(read_limited(&good, 10).unwrap(), "0123456789");
        assert!(read(&dir).unwrap_err().to_string().contains("cannot read"));
    }
}
