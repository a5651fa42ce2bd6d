//! Output of the command line: standard output that ends quietly when the reader goes away
//! (`aeroservo report | head -1`), user-given text made safe for a terminal, and output paths
//! checked before any work is done (folder exists and is writable, extension matches the
//! format). Files themselves are written by [`crate::fileio::write_atomic`].

use std::borrow::Cow;
use std::io::Write;
use std::path::Path;

use anyhow::bail;

/// The reader of standard output has gone away (a closed pipe); `main` exits quietly.
#[derive(Debug, thiserror::Error)]
#[error("standard output closed")]
pub struct BrokenPipe;

/// Writes `text` to standard output (terminal-safe, see [`terminal_safe`]).
///
/// # Errors
/// [`BrokenPipe`] when the reader closed the pipe; any other write error as is.
pub fn print(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match out
        .write_all(terminal_safe(text).as_bytes())
        .and_then(|()| out.flush())
    {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(BrokenPipe.into()),
        Err(e) => Err(anyhow::Error::new(e).context("writing to standard output")),
    }
}

/// `println!` through [`print`]: evaluates to `anyhow::Result<()>`.
#[macro_export]
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::cli::output::print(&format!("{}\n", format_args!($($t)*)))
    };
}

/// `text` with control characters other than newline and tab (terminal escape sequences,
/// carriage returns, bidirectional overrides) written as `\u{..}` escapes.
pub fn terminal_safe(text: &str) -> Cow<'_, str> {
    let unsafe_char = |c: char| {
        (c.is_control() && c != '\n' && c != '\t')
            || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
    };
    if !text.chars().any(unsafe_char) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 16);
    for c in text.chars() {
        if unsafe_char(c) {
            out.extend(c.escape_unicode());
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// Checks an output file before any work: its extension is `ext` (case-insensitive), it is
/// not a folder, and its folder exists and accepts a new file. `flag` names the argument in
/// the messages (`--out`, `--csv`).
///
/// # Errors
/// A message naming `flag` and the path.
pub fn check_output_file(flag: &str, path: &Path, ext: &str) -> anyhow::Result<()> {
    let shown = terminal_safe(&path.display().to_string()).into_owned();
    let got = path.extension().map(|e| e.to_string_lossy().to_lowercase());
    if got.as_deref() != Some(ext) {
        bail!(
            "{flag} {shown}: this output is written as {} — give a file name ending in .{ext}",
            ext.to_uppercase()
        );
    }
    if path.is_dir() {
        bail!("{flag} {shown}: is a folder; give a .{ext} file name");
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    check_output_folder(flag, dir)
}

/// Checks that `dir` is an existing folder in which a new file can be created (a
/// probe file is created and removed).
///
/// # Errors
/// A message naming `flag` and the folder.
pub fn check_output_folder(flag: &str, dir: &Path) -> anyhow::Result<()> {
    let shown = terminal_safe(&dir.display().to_string()).into_owned();
    if !dir.is_dir() {
        bail!("{flag}: output folder {shown} does not exist");
    }
    let probe = dir.join(format!(".aeroservo-write-test-{}", std::process::id()));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(f) => {
            drop(f);
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => bail!("{flag}: cannot write into folder {shown}: {e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_terminal_control_sequences_but_keeps_lines() {
        assert_eq!(terminal_safe("a\nb\tc"), "a\nb\tc");
        assert_eq!(terminal_safe("\u{1b}[31mred"), "\\u{1b}[31mred");
        assert_eq!(terminal_safe("x\ry"), "x\\u{d}y");
        assert_eq!(terminal_safe("\u{9b}2J"), "\\u{9b}2J");
    }

    #[test]
    fn extension_must_match() {
        let dir = std::env::temp_dir();
        let e = check_output_file("--out", &dir.join("x.jpg"), "png").unwrap_err();
        assert!(e.to_string().contains("--out"), "{e}");
        assert!(e.to_string().contains(".png"), "{e}");
        check_output_file("--out", &dir.join("x.PNG"), "png").unwrap();
        let e = check_output_file("--csv", Path::new("/no/such/dir/m.csv"), "csv").unwrap_err();
        assert!(e.to_string().contains("/no/such/dir"), "{e}");
    }
}
