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
    let out = bin()
        .arg("report")
        .args(args)
        .output()
        .expect("run aeroservo");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "args {args:?}: stderr {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    for n in needles {
        assert!(err.contains(n), "args {args:?}: stderr lacks {n:?}: {err}");
    }
    assert_eq!(err.trim().lines().count(), 1, "one message expected: {err}");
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

#[test]
fn rho_must_be_positive() {
    expect_error(&["--rho", "0"], &["--rho", "positive"]);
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
