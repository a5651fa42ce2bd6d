//! The `gui` command's flags are checked before a window opens: a bad requirement flag exits 2
//! naming the flag (no display is needed to see it), and the help lists the requirement flags
//! beside the design flags.

use std::process::Command;

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_aeroservo"));
    // No display: were the flags not checked first, the window would fail instead.
    c.env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY");
    c
}

#[test]
fn a_bad_requirement_flag_is_refused_before_the_window() {
    for (flag, value) in [
        ("--zeta-min", "2"),
        ("--wn-min", "abc"),
        ("--tau-min", "-1"),
    ] {
        let o = bin()
            .args(["gui", flag, value])
            .output()
            .expect("run the binary");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {err}");
        assert!(
            err.contains(flag),
            "{flag} {value}: the flag is not named: {err}"
        );
        assert!(!err.contains("window"), "{flag} {value}: {err}");
        assert!(!err.contains("panicked"), "{flag} {value}: {err}");
    }
}

#[test]
fn the_help_lists_the_requirement_flags() {
    let o = bin()
        .args(["gui", "--help"])
        .output()
        .expect("run the binary");
    let help = String::from_utf8_lossy(&o.stdout);
    for flag in [
        "--k22",
        "--zeta-min",
        "--wn-min",
        "--wn-max",
        "--settling",
        "--tau-min",
    ] {
        assert!(help.contains(flag), "{flag} missing from:\n{help}");
    }
}
