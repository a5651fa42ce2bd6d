//! Atomic file output (native): every file the tool writes (PNG, CSV, JSON, SVG) goes to a
//! temporary file in the destination's own folder, is flushed to disk, and is then renamed
//! over the destination. A failed write (disk full, a file-size limit, an interrupted run)
//! leaves the previous file untouched and no truncated file behind.
//!
//! Rename within one folder is atomic on POSIX file systems (`rename(2)`) and replaces the
//! destination on Windows (`MoveFileExW` with `MOVEFILE_REPLACE_EXISTING`, which is what
//! [`std::fs::rename`] calls).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
///
/// # Errors
/// The I/O error of creating, writing, flushing or renaming the temporary file; the
/// temporary file is removed and `path` is left as it was.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = temp_path(path);
    let result = (|| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// A fresh hidden name beside `path`: `.NAME.PID-N.tmp`.
fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    let tmp_name = format!(".{name}.{}-{n}.tmp", std::process::id());
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(tmp_name),
        _ => PathBuf::from(tmp_name),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("aeroservo-fileio-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn replaces_the_file_and_leaves_no_temporary() {
        let d = dir("replace");
        let p = d.join("out.csv");
        std::fs::write(&p, b"old").unwrap();
        write_atomic(&p, b"new contents").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new contents");
        let left: Vec<_> = std::fs::read_dir(&d).unwrap().collect();
        assert_eq!(left.len(), 1, "only the output remains");
    }

    #[test]
    fn a_failed_write_keeps_the_previous_file() {
        let d = dir("fail");
        // The destination is a non-empty folder: the rename fails after the data was written.
        let p = d.join("busy");
        std::fs::create_dir_all(p.join("inside")).unwrap();
        assert!(write_atomic(&p, b"data").is_err());
        assert!(p.join("inside").is_dir(), "destination untouched");
        let names: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, vec!["busy".to_string()], "temporary removed");
        // A missing folder: nothing is created.
        let missing = d.join("no-such-folder").join("x.png");
        assert!(write_atomic(&missing, b"data").is_err());
        assert!(!missing.exists());
    }
}
