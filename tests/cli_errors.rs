//! Bad input to the CLI: one clear message naming the file/field/parameter, exit status 2,
//! never a panic.

use std::path::PathBuf;
use std::process::Command;

const GOOD: &str = include_str!("../assets/models/elastic_transport.toml");

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_aeroservo"))
}

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("aeroservo-cli-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs `report` with `args` and checks exit 2 with every `needles` in stderr.
fn expect_error(args: &[&str], needles: &[&str]) {
    let mut full = vec!["report"];
    full.extend_from_slice(args);
    expect_exit_2(&full, needles);
}

/// Runs the command line `args` (subcommand first) with a 60 s limit and checks exit 2 with
/// one message on stderr containing every `needles`.
fn expect_exit_2(args: &[&str], needles: &[&str]) {
    let mut child = bin()
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run aeroservo");
    let t0 = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > std::time::Duration::from_secs(60) {
            let _ = child.kill();
            panic!("args {args:?}: no answer within 60 s (hang)");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(2), "args {args:?}: stderr {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    for n in needles {
        assert!(err.contains(n), "args {args:?}: stderr lacks {n:?}: {err}");
    }
    if !err.starts_with("error:") {
        // (clap's own parse errors add a usage hint)
        assert_eq!(err.trim().lines().count(), 1, "one message expected: {err}");
    }
}

fn test_model(name: &str) -> String {
    format!("{}/tests/models/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Finding 8: extreme entries, special files and oversized files are refused with a message
/// naming the file and the field, without hanging.
#[test]
fn finding_08_limits_on_entries_and_files() {
    let huge = write(
        "huge_entry.toml",
        &GOOD.replacen(
            "[[-0.517, 3.85, 0.150, 4.24]",
            "[[-1.4e154, 3.85, 0.150, 4.24]",
            1,
        ),
    );
    let big = write(
        "big_entry.toml",
        &GOOD.replacen("[-292, -182]", "[1e150, -182]", 1),
    );
    let tiny = write(
        "tiny_entry.toml",
        &GOOD.replacen(
            "[-0.0591, -0.0165, 0.764, -0.986]",
            "[-0.0591, -0.0165, 0.764, -1e-300]",
            1,
        ),
    );
    let many_states = {
        let names: Vec<String> = (0..1001).map(|i| format!("\"x{i}\"")).collect();
        let text = GOOD.replacen(
            "states = [",
            &format!("states = [{}, ", names.join(", ")),
            1,
        );
        write("many_states.toml", &text)
    };
    let oversized = {
        let p = write("oversized.toml", "");
        std::fs::File::options()
            .write(true)
            .open(&p)
            .unwrap()
            .set_len(65 * 1024 * 1024)
            .unwrap();
        p
    };
    let not_utf8 = {
        let p = write("binary.toml", "");
        std::fs::write(&p, [0x6e, 0x61, 0x6d, 0x65, 0xff, 0xfe, 0x00]).unwrap();
        p
    };
    let folder = std::env::temp_dir();
    let cases: Vec<(Vec<String>, Vec<&str>)> = vec![
        (
            vec![
                "report".into(),
                "--model".into(),
                huge.display().to_string(),
            ],
            vec!["huge_entry.toml", "A", "entry (1, 1)", "limit"],
        ),
        (
            vec![
                "snapshot".into(),
                "--view".into(),
                "rlocus".into(),
                "--out".into(),
                folder.join("x.png").display().to_string(),
                "--model".into(),
                huge.display().to_string(),
            ],
            vec!["huge_entry.toml", "A", "limit"],
        ),
        (
            vec![
                "map".into(),
                "--no-png".into(),
                "--model".into(),
                huge.display().to_string(),
            ],
            vec!["huge_entry.toml", "A", "limit"],
        ),
        (
            vec!["report".into(), "--model".into(), big.display().to_string()],
            vec!["big_entry.toml", "B", "entry (1, 1) = 1e150", "1e12"],
        ),
        (
            // found by tests/fuzz.rs: a non-zero 1e-300 made σ_min 13 % off
            vec![
                "report".into(),
                "--model".into(),
                tiny.display().to_string(),
            ],
            vec!["tiny_entry.toml", "A", "entry (4, 4) = -1e-300", "write 0"],
        ),
        (
            vec![
                "report".into(),
                "--model".into(),
                many_states.display().to_string(),
            ],
            vec!["many_states.toml", "states", "1005 states", "limit is 1000"],
        ),
        (
            vec![
                "report".into(),
                "--model".into(),
                oversized.display().to_string(),
            ],
            vec!["oversized.toml", "file", "64 MiB"],
        ),
        (
            vec![
                "report".into(),
                "--model".into(),
                not_utf8.display().to_string(),
            ],
            vec!["binary.toml", "file", "not UTF-8"],
        ),
        (
            vec!["report".into(), "--model".into(), "/dev/urandom".into()],
            vec!["/dev/urandom", "character device", "not a regular file"],
        ),
        (
            vec![
                "report".into(),
                "--model".into(),
                folder.display().to_string(),
            ],
            vec!["folder", "not a regular file"],
        ),
    ];
    for (args, needles) in &cases {
        let args: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        expect_exit_2(&args, needles);
    }
}

/// Finding 8: a FIFO given as `--model` is refused at once (never opened for a blocking read).
#[cfg(unix)]
#[test]
fn finding_08_fifo_does_not_block() {
    let dir = std::env::temp_dir().join(format!("aeroservo-cli-fifo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("model.fifo");
    let _ = std::fs::remove_file(&fifo);
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        println!("SKIPPED: mkfifo not available");
        return;
    }
    expect_exit_2(
        &["report", "--model", fifo.to_str().unwrap()],
        &["model.fifo", "FIFO", "not a regular file"],
    );
}

/// Finding 9: `bench --updates` has a documented cap; a closed pipe ends `report` quietly.
#[test]
fn finding_09_updates_cap_and_broken_pipe() {
    for (v, needle) in [
        (
            "18446744073709551615",
            "--updates = 18446744073709551615 is out of range",
        ),
        ("1000000000000", "1 to 100000"),
        ("0", "--updates = 0"),
        ("-5", "--updates = -5"),
        ("1e12", "--updates"),
    ] {
        expect_exit_2(&["bench", "--updates", v], &[needle]);
    }
    for args in [vec!["report"], vec!["report", "--json"]] {
        let mut child = bin()
            .args(&args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // `| head -0`: the reader is gone before the first line
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
    }
}

/// Finding 10: the map grid has a documented limit, checked before any work.
#[test]
fn finding_10_map_grid_limit() {
    expect_exit_2(
        &[
            "map",
            "--no-png",
            "--cpu",
            "--x",
            "k22:0:0.2:4096",
            "--y",
            "k11:-0.2:0:4096",
        ],
        &["--x × --y", "16777216 grid points", "limit is 4194304"],
    );
    expect_exit_2(
        &["map", "--no-png", "--x", "k22:0:0.2:5000"],
        &["--x k22:0:0.2:5000", "4096"],
    );
    expect_exit_2(&["map", "--no-png", "--freqs", "-3"], &["--freqs = -3"]);
    expect_exit_2(
        &["map", "--no-png", "--freqs", "1"],
        &["--freqs = 1", "2 to 65536"],
    );
}

/// Finding 11: every message names the parameter as the user wrote it, or the file and field.
#[test]
fn finding_11_messages_name_the_input() {
    let undetectable = test_model("undetectable.toml");
    let imag = test_model("imag_axis.toml");
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["report", "--k22", "1e308"], vec!["--k22 = 1e308"]),
        (vec!["report", "--kcf", "-1e7"], vec!["--kcf = -1e7"]),
        (vec!["report", "--k11", "inf"], vec!["--k11 = inf"]),
        // found by tests/fuzz.rs: a subnormal gain made σ_min 2 % off
        (
            vec!["report", "--k11", "-5e-324"],
            vec!["--k11 = -5e-324", "write 0"],
        ),
        (vec!["report", "--p", "1e308"], vec!["--p = 1e308"]),
        (vec!["report", "--ltr-q", "1e300"], vec!["--ltr-q = 1e300"]),
        (vec!["report", "--rho", "1e-300"], vec!["--rho = 1e-300"]),
        (vec!["report", "--rho", "nan"], vec!["--rho = nan"]),
        (vec!["report", "--k22", "abc"], vec!["--k22", "abc"]),
        (
            vec![
                "snapshot",
                "--view",
                "rlocus",
                "--out",
                "/tmp/x.png",
                "--k22",
                "1e308",
            ],
            vec!["--k22 = 1e308"],
        ),
        (vec!["map", "--no-png", "--p", "1e308"], vec!["--p = 1e308"]),
        (
            vec![
                "report",
                "--design",
                "model-following",
                "--model",
                &undetectable,
            ],
            vec![
                "undetectable.toml",
                "(A, C) is not detectable",
                "measurements cannot see",
            ],
        ),
        (
            vec!["report", "--model", &undetectable],
            vec!["undetectable.toml", "(A, C) is not detectable"],
        ),
    ];
    for (args, needles) in &cases {
        expect_exit_2(args, needles);
    }
    // The unstable mode is blamed on detectability, never on stabilizability ((A, B) is
    // stabilizable: the LQR on the followed outputs, which see the mode, succeeds).
    let out = bin()
        .args([
            "report",
            "--design",
            "model-following",
            "--model",
            &undetectable,
        ])
        .output()
        .unwrap();
    assert!(!String::from_utf8_lossy(&out.stderr).contains("stabilizable"));
    // The classical loop cannot move the hidden pole: the report says the closed loop is
    // unstable instead of certifying a delay.
    let out = bin()
        .args(["report", "--design", "classical", "--model", &undetectable])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("UNSTABLE"));
    // Poles exactly on the imaginary axis (±2j, 0): a valid model, designed without a
    // singular-solve failure.
    let out = bin().args(["report", "--model", &imag]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(!err.contains("Hessenberg"), "{err}");
}

#[test]
fn missing_file() {
    expect_error(
        &["--model", "/nonexistent/model.toml"],
        &["/nonexistent/model.toml", "cannot read"],
    );
}

#[test]
fn malformed_toml() {
    let p = write("malformed.toml", "name = \"x\"\nA = [[1, 2\n");
    expect_error(
        &["--model", p.to_str().unwrap()],
        &["malformed.toml", "toml"],
    );
}

#[test]
fn wrong_dimensions() {
    let text = GOOD.replace("[-38.4, 17.7]]", "[-38.4, 17.7, 3.0]]");
    let p = write("dims.toml", &text);
    expect_error(
        &["--model", p.to_str().unwrap()],
        &["dims.toml", "B", "row 4 has 3 entries, expected 2"],
    );
}

#[test]
fn non_finite_number() {
    let text = GOOD.replace("[-292, -182]", "[nan, -182]");
    let p = write("nan.toml", &text);
    expect_error(
        &["--model", p.to_str().unwrap()],
        &["nan.toml", "B", "not finite"],
    );
}

#[test]
fn unknown_output_name() {
    let text = GOOD.replace(
        "feedback = [\"q\", \"q_cockpit\"]",
        "feedback = [\"q\", \"pitch\"]",
    );
    let p = write("names.toml", &text);
    expect_error(
        &["--model", p.to_str().unwrap()],
        &["names.toml", "feedback", "unknown output \"pitch\""],
    );
}

/// Finding 12: outputs are checked before any work, written atomically, extensions match the
/// format, negative numbers reach the range checks, and model strings print escaped.
#[test]
fn finding_12_outputs_and_arguments() {
    let dir = std::env::temp_dir().join(format!("aeroservo-cli-out-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("map.csv");
    let _ = std::fs::remove_file(&csv);
    let missing = dir.join("no-such-folder").join("map.png");
    let cases: Vec<(Vec<String>, Vec<&str>)> = vec![
        (
            vec![
                "map".into(),
                "--x".into(),
                "k22:0:0.2:4".into(),
                "--y".into(),
                "k11:-0.2:0:4".into(),
                "--csv".into(),
                csv.display().to_string(),
                "--out".into(),
                missing.display().to_string(),
            ],
            vec!["--out", "no-such-folder", "does not exist"],
        ),
        (
            vec![
                "snapshot".into(),
                "--view".into(),
                "rlocus".into(),
                "--out".into(),
                dir.join("x.jpg").display().to_string(),
            ],
            vec!["--out", "x.jpg", ".png"],
        ),
        (
            vec![
                "map".into(),
                "--out".into(),
                dir.join("m.svg").display().to_string(),
            ],
            vec!["--out", "m.svg", ".png"],
        ),
        (
            vec![
                "map".into(),
                "--no-png".into(),
                "--csv".into(),
                dir.join("m.txt").display().to_string(),
            ],
            vec!["--csv", "m.txt", ".csv"],
        ),
        (
            vec![
                "snapshot".into(),
                "--view".into(),
                "rlocus".into(),
                "--out".into(),
                dir.join("t.png").display().to_string(),
                "--tau".into(),
                "-1".into(),
            ],
            vec!["--tau = -1 is out of range"],
        ),
        (
            vec![
                "snapshot".into(),
                "--view".into(),
                "rlocus".into(),
                "--out".into(),
                dir.join("t.png").display().to_string(),
                "--width".into(),
                "-1".into(),
            ],
            vec!["--width = -1 is out of range"],
        ),
    ];
    for (args, needles) in &cases {
        let args: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        expect_exit_2(&args, needles);
    }
    assert!(
        !csv.exists(),
        "map wrote the CSV before discovering the PNG folder is missing"
    );

    // A write that fails part-way (file-size limit) keeps the previous file and leaves no
    // temporary behind.
    std::fs::write(&csv, "previous good map\n").unwrap();
    let script = format!(
        "trap '' XFSZ; ulimit -f 1; exec '{}' map --cpu --no-png --x k22:0:0.2:16 --y k11:-0.2:0:16 --freqs 64 --csv '{}'",
        env!("CARGO_BIN_EXE_aeroservo"),
        csv.display()
    );
    let out = Command::new("sh").arg("-c").arg(&script).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--csv"), "{err}");
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap(),
        "previous good map\n"
    );
    let leftovers: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");

    // Terminal escape codes in a model name are printed escaped.
    let evil = write(
        "evil.toml",
        &GOOD.replacen(
            "name = ",
            "name = \"\\u001b[2J\\u001b]0;pwned\\u0007\" #",
            1,
        ),
    );
    let out = bin()
        .args(["report", "--design", "classical", "--model"])
        .arg(&evil)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        !text.contains('\u{1b}') && !text.contains('\u{7}'),
        "raw escape printed"
    );
    assert!(
        text.contains("\\u{1b}[2J"),
        "escaped name expected: {}",
        &text[..200.min(text.len())]
    );
}

#[test]
fn rho_must_be_positive() {
    expect_error(&["--rho", "0"], &["--rho = 0", "out of range"]);
    expect_error(&["--rho", "-3"], &["--rho"]);
}

#[test]
fn singular_hb() {
    // make the α row of C a multiple of the q row: H·B is singular
    let text = GOOD.replace(
        "[[0.000480, -0.0000247, -0.0188, -0.02867],",
        "[[0.00294, 0.00340, -0.0528, 0.1098],",
    );
    let p = write("hb.toml", &text);
    expect_error(
        &[
            "--model",
            p.to_str().unwrap(),
            "--design",
            "model-following",
        ],
        &["followed", "H·B is singular"],
    );
}

#[test]
fn unstabilizable_lqr() {
    // an unstable mode (x4, eigenvalue +0.5) that neither input reaches and that is decoupled
    let text = GOOD
        .replace(
            "[-0.0591, -0.0165, 0.764, -0.986]]",
            "[0.0, 0.0, 0.0, 0.5]]",
        )
        .replace("[-38.4, 17.7]]", "[0.0, 0.0]]")
        .replace(
            "[0.0438, 0.0164, -0.0128, -2.06]",
            "[0.0438, 0.0164, -0.0128, 0.0]",
        )
        .replace("[-0.517, 3.85, 0.150, 4.24]", "[-0.517, 3.85, 0.150, 0.0]")
        .replace(
            "[-9.39, -0.318, -0.523, -4.67]",
            "[-9.39, -0.318, -0.523, 0.0]",
        );
    let p = write("unstab.toml", &text);
    expect_error(
        &[
            "--model",
            p.to_str().unwrap(),
            "--design",
            "model-following",
        ],
        &["stabiliz"],
    );
}

#[test]
fn report_succeeds_on_the_derivative_model() {
    let out = bin()
        .args(["report", "--json", "--model"])
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/assets/models/elastic_transport_derivatives.toml"
        ))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["literal"]["eq37_omega_sq_f1"]["total"].as_f64().is_some());
}

#[test]
fn json_has_the_documented_keys() {
    let out = bin().args(["report", "--json"]).output().unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for path in [
        "/model/poles",
        "/model/modes",
        "/model/transmission_zeros/feedback",
        "/model/transmission_zeros/followed",
        "/model/transfer_functions/0/gain",
        "/classical/gains/k22",
        "/classical/closed_loop_poles",
        "/classical/modes",
        "/classical/robustness/sigma_min",
        "/classical/robustness/sigma_min_freq_rad_s",
        "/classical/robustness/tau_max_s",
        "/classical/robustness/tau_max_freq_rad_s",
        "/classical/analytic/gain",
        "/classical/analytic/zeros",
        "/classical/analytic/poles",
        "/classical/analytic/max_rel_error",
        "/model_following/rho",
        "/model_following/ltr_q",
        "/model_following/state_feedback_gain",
        "/model_following/state_feedback_poles",
        "/model_following/modes",
        "/model_following/robustness_state_feedback/tau_max_s",
        "/model_following/robustness/tau_max_s",
        "/model_following/observer_poles",
        "/requirements/targets/zeta_min",
        "/requirements/targets/tau_min_s",
        "/requirements/poles_checked/model_following",
        "/requirements/classical/pass",
        "/requirements/classical/checks/0/measured",
        "/requirements/model_following/checks/0/worst_pole",
    ] {
        assert!(v.pointer(path).is_some(), "missing {path}");
    }
    assert_eq!(
        v.pointer("/model_following/state_feedback_gain/0")
            .unwrap()
            .as_array()
            .unwrap()
            .len(),
        5
    );
    let modes = v
        .pointer("/model_following/modes")
        .unwrap()
        .as_array()
        .unwrap();
    assert_eq!(modes.len(), 2, "the δ pole at −100 is not a mode");
    let wn0 = modes[0]["wn"].as_f64().unwrap();
    let wn1 = modes[1]["wn"].as_f64().unwrap();
    assert!(wn0 < wn1);
}

#[test]
fn unbounded_tau_is_null() {
    // all gains zero: L ≡ 0, σ_min = ∞ ⇒ τ_max null
    let out = bin()
        .args([
            "report",
            "--json",
            "--design",
            "classical",
            "--k22",
            "0",
            "--kcf",
            "0",
            "--k11",
            "0",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v
        .pointer("/classical/robustness/tau_max_s")
        .unwrap()
        .is_null());
}

/// `report --json` checks the requirements given as flags on both designs: the paper's
/// designs pass the defaults, ζ_min = 0.9 fails the ζ check of both (their aeroelastic mode
/// has ζ ≈ 0.12) and nothing else, `off` drops a check, and the text report lists ✔/✘.
#[test]
fn report_json_checks_the_requirements() {
    let json = |args: &[&str]| -> serde_json::Value {
        let out = bin()
            .arg("report")
            .arg("--json")
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let names = |v: &serde_json::Value, design: &str| -> Vec<(String, bool)> {
        v["requirements"][design]["checks"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| {
                (
                    c["name"].as_str().unwrap().to_string(),
                    c["pass"].as_bool().unwrap(),
                )
            })
            .collect()
    };
    let v = json(&[]);
    for design in ["classical", "model_following"] {
        assert_eq!(v["requirements"][design]["pass"], true, "{design}");
        assert_eq!(names(&v, design).len(), 5);
    }
    assert_eq!(v["requirements"]["targets"]["zeta_min"], 0.1);
    let v = json(&["--zeta-min", "0.9", "--settling", "off", "--tau-min", "0.3"]);
    assert!(v["requirements"]["targets"]["settling_s"].is_null());
    for design in ["classical", "model_following"] {
        assert_eq!(v["requirements"][design]["pass"], false, "{design}");
        let checks = names(&v, design);
        assert!(!checks.iter().any(|(n, _)| n == "settling_s"));
        let failed: Vec<&str> = checks
            .iter()
            .filter(|(_, p)| !p)
            .map(|(n, _)| n.as_str())
            .collect();
        // τ_max: 0.27 s classical, 0.35 s model following.
        let expect: &[&str] = if design == "classical" {
            &["zeta_min", "tau_min_s"]
        } else {
            &["zeta_min"]
        };
        assert_eq!(failed, expect, "{design}");
        let z = v["requirements"][design]["checks"][0]["measured"]
            .as_f64()
            .unwrap();
        assert!((0.11..0.14).contains(&z), "{design}: ζ = {z}");
    }
    let out = bin()
        .args(["report", "--zeta-min", "0.9"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("== Requirements =="), "{text}");
    assert!(text.contains("classical: FAIL"), "{text}");
    assert!(text.contains("✘ ζ ≥ 0.9: 0.124"), "{text}");
    assert!(text.contains("✔ ωn ≥ 1 rad/s"), "{text}");
}

/// Bad requirement flags: exit 2 with one message naming the flag.
#[test]
fn bad_requirement_flags_name_the_flag() {
    expect_error(
        &["--zeta-min", "1.5"],
        &["--zeta-min = 1.5", "damping ratio"],
    );
    expect_error(
        &["--settling", "0"],
        &["--settling = 0", "settling time > 0"],
    );
    expect_error(&["--tau-min", "inf"], &["--tau-min = inf", "finite"]);
    expect_error(
        &["--wn-min", "12"],
        &["--wn-min = 12, --wn-max = 10", "ωn band is empty"],
    );
    expect_error(&["--wn-max", "fast"], &["--wn-max", "`off`"]);
}
