//! Fuzz harness over model-file text and design inputs (proptest-driven generation, no
//! shrinking: every case is counted and every finding listed).
//!
//! Each case is one of
//! * **model text**: a shipped or test model (`assets/models`, `tests/models`, ≤ 8 states)
//!   mutated 1–4 times — numbers replaced by extremes (`nan`, `inf`, `1e308`, `1.4e154`,
//!   subnormals, the limit ± one ulp, random magnitudes) or by non-numbers, lines deleted,
//!   duplicated or swapped (missing fields, wrong shapes), garbage bytes inserted, the text
//!   truncated, names renamed — then parsed and, when valid, designed with random inputs;
//! * **design inputs**: a valid small model with gains k22, kcf, k11, p, ρ, q_ltr drawn from
//!   typical values, zero, tiny, the documented limits and beyond (through the command line's
//!   own validation, [`DesignFlags::inputs`]).
//!
//! Each case must end, within a time limit and without a panic, in either
//! * an error with a message (a model error naming the origin and field, or a core error), or
//! * a design whose numbers are finite and agree with a second path: the classical and
//!   model-following closed-loop poles with the eigenvalues of the closed-loop `A` recomputed
//!   by nalgebra's real Schur form (another algorithm than the crate's), the observer poles with
//!   eig(A − L·C_y) formed here, and σ_min[I + L⁻¹] at sampled grid frequencies with a direct
//!   complex LU solve of (jωI − A) and an SVD.
//!
//! `cargo test --test fuzz` runs [`DEFAULT_CASES`] cases; `AEROSERVO_FUZZ_CASES=N` sets the
//! count, `AEROSERVO_FUZZ_SEED` the seed and `AEROSERVO_FUZZ_SECONDS` an optional wall-clock
//! budget after which the workers stop (bench/fuzz.sh: 100 000 in release).

use std::sync::mpsc;
use std::time::{Duration, Instant};

use aeroservo::cli::design_flags::{DesignFlags, Written};
use aeroservo::core::design::model::Model;
use aeroservo::core::design::pipeline::{run, DesignInputs, Studio};
use aeroservo::core::lti::linalg::singular_values_complex;
use nalgebra::{Complex, DMatrix};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// Cases in the test command.
const DEFAULT_CASES: usize = 2000;

/// The base texts (small models; the 24–96-state ones are left to tests/general_models.rs).
const BASES: &[(&str, &str)] = &[
    (
        "elastic_transport.toml",
        include_str!("../assets/models/elastic_transport.toml"),
    ),
    (
        "elastic_transport_derivatives.toml",
        include_str!("../assets/models/elastic_transport_derivatives.toml"),
    ),
    ("cb_rank1.toml", include_str!("models/cb_rank1.toml")),
    ("d_nonzero.toml", include_str!("models/d_nonzero.toml")),
    (
        "d_nonzero_stable.toml",
        include_str!("models/d_nonzero_stable.toml"),
    ),
    ("hf_mode_150.toml", include_str!("models/hf_mode_150.toml")),
    ("hf_mode_850.toml", include_str!("models/hf_mode_850.toml")),
    ("imag_axis.toml", include_str!("models/imag_axis.toml")),
    (
        "light_cl_mode.toml",
        include_str!("models/light_cl_mode.toml"),
    ),
    ("stiff.toml", include_str!("models/stiff.toml")),
    (
        "undetectable.toml",
        include_str!("models/undetectable.toml"),
    ),
    (
        "unstable_mode.toml",
        include_str!("models/unstable_mode.toml"),
    ),
];

/// Replacement tokens for numbers: extremes, the limits, non-numbers.
const EXTREMES: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "+inf",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1.4e154",
    "-1.4e154",
    "1e150",
    "1e12",
    "-1e12",
    "1.0000000000000002e12",
    "1e13",
    "0",
    "-0.0",
    "0.0",
    "1e-300",
    "5e-324",
    "-5e-324",
    "2.2250738585072014e-308",
    "1e-12",
    "1e6",
    "-1e6",
    "1e9",
    "\"1\"",
    "[]",
    "[1]",
    "true",
    "1_000",
    "0x10",
    "1e",
    "--1",
    ".5",
    "1.",
    "",
    "{}",
    "1e99999",
];

/// Names to substitute into strings.
const NAMES: &[&str] = &[
    "q",
    "alpha",
    "q_cockpit",
    "x1",
    "",
    "\\u001b[31m",
    "pitch",
    "q\\n",
    "élévateur",
    "δ",
];

fn draw<S: Strategy>(runner: &mut TestRunner, s: &S) -> S::Value {
    s.new_tree(runner)
        .map(|t| t.current())
        .unwrap_or_else(|e| panic!("strategy failed: {e}"))
}

fn below(runner: &mut TestRunner, n: usize) -> usize {
    if n == 0 {
        0
    } else {
        (runner.rng().next_u64() % n as u64) as usize
    }
}

/// A random finite number of random magnitude and sign.
fn random_number(runner: &mut TestRunner) -> String {
    let exp = draw(runner, &(-320i32..=320));
    let mant = draw(runner, &(-10.0f64..10.0));
    format!("{:e}", mant * 10f64.powi(exp))
}

/// Byte ranges of the number tokens of `text`.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            || (matches!(b[i], b'-' | b'+' | b'.') && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let in_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts && !in_word {
            let s = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit()
                    || matches!(b[i], b'.' | b'e' | b'E' | b'_')
                    || (matches!(b[i], b'-' | b'+') && matches!(b[i - 1], b'e' | b'E')))
            {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

/// One mutation of `text`.
fn mutate(runner: &mut TestRunner, text: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    if lines.is_empty() {
        return String::from_utf8_lossy(&draw(
            runner,
            &proptest::collection::vec(any::<u8>(), 0..64),
        ))
        .into_owned();
    }
    match below(runner, 10) {
        0..=3 => {
            let spans = number_spans(text);
            if spans.is_empty() {
                return text.to_string();
            }
            let (s, e) = spans[below(runner, spans.len())];
            let rep = if below(runner, 3) == 0 {
                random_number(runner)
            } else {
                EXTREMES[below(runner, EXTREMES.len())].to_string()
            };
            format!("{}{}{}", &text[..s], rep, &text[e..])
        }
        4 => {
            let k = below(runner, lines.len());
            let mut l = lines.clone();
            l.remove(k);
            l.join("\n")
        }
        5 => {
            let k = below(runner, lines.len());
            let mut l = lines.clone();
            l.insert(k, lines[k]);
            l.join("\n")
        }
        6 => {
            let (a, b) = (below(runner, lines.len()), below(runner, lines.len()));
            let mut l = lines.clone();
            l.swap(a, b);
            l.join("\n")
        }
        7 => {
            let garbage: Vec<u8> = draw(runner, &proptest::collection::vec(any::<u8>(), 1..12));
            let mut bytes = text.as_bytes().to_vec();
            let at = below(runner, bytes.len() + 1);
            bytes.splice(at..at, garbage);
            String::from_utf8_lossy(&bytes).into_owned()
        }
        8 => {
            let mut at = below(runner, text.len() + 1);
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            text[..at].to_string()
        }
        _ => {
            // Rename one quoted string.
            let quotes: Vec<usize> = text.match_indices('"').map(|(i, _)| i).collect();
            if quotes.len() < 2 {
                return text.to_string();
            }
            let k = below(runner, quotes.len() / 2) * 2;
            let (s, e) = (quotes[k], quotes[k + 1]);
            let name = NAMES[below(runner, NAMES.len())];
            format!("{}\"{}\"{}", &text[..s], name, &text[e + 1..])
        }
    }
}

/// A gain as the user might type it.
fn gain_text(runner: &mut TestRunner, typical: f64) -> String {
    match below(runner, 8) {
        0 => "0".into(),
        1 => EXTREMES[below(runner, EXTREMES.len())].to_string(),
        2 => random_number(runner),
        3 => format!("{:e}", draw(runner, &(-1e6f64..1e6))),
        _ => format!("{}", typical * draw(runner, &(-4.0f64..4.0))),
    }
}

fn log_uniform(runner: &mut TestRunner, lo: f64, hi: f64) -> String {
    let t = draw(runner, &(0.0f64..1.0));
    format!("{:e}", (lo.ln() + (hi.ln() - lo.ln()) * t).exp())
}

/// Design flags: each of the six parameters given with probability ½.
fn design_flags(runner: &mut TestRunner) -> DesignFlags {
    let maybe = |runner: &mut TestRunner, f: &dyn Fn(&mut TestRunner) -> String| {
        if below(runner, 2) == 0 {
            None
        } else {
            Some(f(runner))
        }
    };
    let parse = |s: Option<String>| s.and_then(|s| s.parse::<Written>().ok());
    DesignFlags {
        model: None,
        k22: parse(maybe(runner, &|r| gain_text(r, 0.05))),
        kcf: parse(maybe(runner, &|r| gain_text(r, -1.5))),
        k11: parse(maybe(runner, &|r| gain_text(r, -0.05))),
        p: parse(maybe(runner, &|r| gain_text(r, 0.6))),
        rho: parse(maybe(runner, &|r| match below(r, 4) {
            0 => EXTREMES[below(r, EXTREMES.len())].to_string(),
            _ => log_uniform(r, 1e-7, 1e10),
        })),
        ltr_q: parse(maybe(runner, &|r| match below(r, 4) {
            0 => EXTREMES[below(r, EXTREMES.len())].to_string(),
            1 => "0".into(),
            _ => log_uniform(r, 1e-3, 1e9),
        })),
    }
}

/// A generated case.
#[derive(Clone, Debug)]
struct Case {
    kind: &'static str,
    base: &'static str,
    text: String,
    flags: DesignFlags,
}

fn generate(runner: &mut TestRunner) -> Case {
    let (base, text) = BASES[below(runner, BASES.len())];
    let flags = if below(runner, 3) == 0 {
        design_flags(runner)
    } else {
        DesignFlags::default()
    };
    if below(runner, 3) == 0 {
        return Case {
            kind: "design inputs",
            base,
            text: text.to_string(),
            flags: design_flags(runner),
        };
    }
    let mut t = text.to_string();
    for _ in 0..1 + below(runner, 4) {
        t = mutate(runner, &t);
    }
    Case {
        kind: "model text",
        base,
        text: t,
        flags,
    }
}

/// What a case ended in.
#[derive(Debug)]
enum Outcome {
    /// Refused with a message (checked in [`run_case`]).
    Refused,
    /// Designed; the checks passed.
    Designed,
    /// A result that breaks an invariant.
    Finding(String),
}

fn cplx_eig(a: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    let s = nalgebra::Schur::try_new(a.clone(), 1e-15, 100_000)?;
    Some(s.complex_eigenvalues().iter().copied().collect())
}

/// Whether `got` and `want` are the same multiset within `tol` (greedy nearest matching).
fn same_poles(got: &[Complex<f64>], want: &[Complex<f64>], tol: f64) -> Result<(), String> {
    if got.len() != want.len() {
        return Err(format!(
            "{} poles reported, {} eigenvalues",
            got.len(),
            want.len()
        ));
    }
    let mut free: Vec<Complex<f64>> = want.to_vec();
    for g in got {
        let (k, d) = free
            .iter()
            .enumerate()
            .map(|(k, w)| (k, (w - g).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, f64::INFINITY));
        if d.is_nan() || d > tol {
            return Err(format!(
                "pole {g} has no eigenvalue within {tol:e} (nearest {d:e})"
            ));
        }
        free.swap_remove(k);
    }
    Ok(())
}

fn check_poles(what: &str, reported: &[Complex<f64>], a: &DMatrix<f64>) -> Result<(), String> {
    if reported
        .iter()
        .any(|p| !(p.re.is_finite() && p.im.is_finite()))
    {
        return Err(format!("{what}: non-finite pole reported"));
    }
    let Some(eig) = cplx_eig(a) else {
        return Ok(()); // the second path did not converge: nothing to compare
    };
    let scale = 1.0 + a.norm();
    same_poles(reported, &eig, 1e-5 * scale).map_err(|e| format!("{what}: {e}"))
}

/// σ_min[I + L⁻¹] at ω by a direct complex solve; `None` when ill conditioned.
fn sigma_direct(l: &aeroservo::core::lti::statespace::StateSpace, w: f64) -> Option<f64> {
    let n = l.a.nrows();
    let m = l.b.ncols();
    let c = |x: &DMatrix<f64>| x.map(|v| Complex::new(v, 0.0));
    let jw = Complex::new(0.0, w);
    let sia = DMatrix::<Complex<f64>>::identity(n, n) * jw - c(&l.a);
    // faer's SVD (nalgebra's loses small singular values, see core::lti::linalg).
    let sv = singular_values_complex(&sia).ok()?;
    let (smax, smin) = (sv[0], sv[sv.len() - 1]);
    if !(smin > 0.0 && smax / smin < 1e8) {
        return None;
    }
    let x = sia.lu().solve(&c(&l.b))?;
    let lw = c(&l.c) * x + c(&l.d);
    let ipl = DMatrix::<Complex<f64>>::identity(m, m) + &lw;
    let sv = singular_values_complex(&ipl).ok()?;
    let (smax, smin) = (sv[0], sv[sv.len() - 1]);
    if !(smin > 0.0 && smax / smin < 1e8) {
        return None;
    }
    // I + L⁻¹ = L⁻¹(I + L)  ⇒  σ_min = 1/σ_max[(I + L)⁻¹ L].
    let t = ipl.lu().solve(&lw)?;
    let smax_t = singular_values_complex(&t).ok()?[0];
    Some(if smax_t == 0.0 {
        f64::INFINITY
    } else {
        1.0 / smax_t
    })
}

fn check_sigma(
    what: &str,
    loop_ss: &aeroservo::core::lti::statespace::StateSpace,
    omega: &[f64],
    sigma: &[f64],
) -> Result<(), String> {
    if omega.len() != sigma.len() {
        return Err(format!(
            "{what}: {} frequencies, {} σ values",
            omega.len(),
            sigma.len()
        ));
    }
    if sigma.iter().any(|s| s.is_nan() || *s < 0.0) {
        return Err(format!("{what}: σ_min NaN or negative on the grid"));
    }
    for k in [
        0,
        omega.len() / 3,
        omega.len() / 2,
        omega.len().saturating_sub(1),
    ] {
        let (Some(&w), Some(&s)) = (omega.get(k), sigma.get(k)) else {
            continue;
        };
        let Some(d) = sigma_direct(loop_ss, w) else {
            continue;
        };
        if d > 1e10 && s > 1e10 {
            continue;
        }
        if (d - s).abs() > 1e-6 * (1.0 + d) {
            return Err(format!(
                "{what}: σ_min({w} rad/s) = {s} but a direct solve gives {d}"
            ));
        }
    }
    Ok(())
}

/// `reported` holds every eigenvalue of `a` (within the tolerance) plus exactly one more,
/// real and negative (the followed-model state δ of the augmented LQR problem).
fn check_poles_plus_one(
    what: &str,
    reported: &[Complex<f64>],
    a: &DMatrix<f64>,
) -> Result<(), String> {
    if reported
        .iter()
        .any(|p| !(p.re.is_finite() && p.im.is_finite()))
    {
        return Err(format!("{what}: non-finite pole reported"));
    }
    let Some(eig) = cplx_eig(a) else {
        return Ok(());
    };
    let tol = 1e-5 * (1.0 + a.norm());
    let mut left: Vec<Complex<f64>> = reported.to_vec();
    for e in &eig {
        let Some((k, d)) = left
            .iter()
            .enumerate()
            .map(|(k, p)| (k, (p - e).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            return Err(format!("{what}: fewer poles than states"));
        };
        if d.is_nan() || d > tol {
            return Err(format!(
                "{what}: eigenvalue {e} not reported (nearest at {d:e})"
            ));
        }
        left.swap_remove(k);
    }
    match left.as_slice() {
        [p] if p.im.abs() <= tol && p.re < 0.0 => Ok(()),
        other => Err(format!(
            "{what}: left over {other:?}, expected one real negative pole"
        )),
    }
}

fn check_design(s: &Studio) -> Result<(), String> {
    let cl = &s.classical;
    check_poles(
        "classical closed loop",
        &cl.closed_loop_poles,
        &cl.closed_loop.a,
    )?;
    let sys = &s.plant.sys;
    let g = &s.plant.g;
    if g.d.iter().all(|v| *v == 0.0) {
        // The closed loop formed here, independently: u = −K·C_fb·x + P·δ.
        let a_cl = &sys.a - &sys.b * &cl.k * &g.c;
        check_poles(
            "classical closed loop (A − B·K·C_fb)",
            &cl.closed_loop_poles,
            &a_cl,
        )?;
    }
    let r = &cl.robustness;
    check_sigma("classical σ_min", &cl.loop_ss, &r.omega_rad_s, &r.sigma_min)?;
    if r.sigma_min_min.is_nan() {
        return Err("classical: σ_min NaN".into());
    }
    if let Some(t) = r.tau_max_s {
        if !(t.is_finite() && t >= 0.0) {
            return Err(format!("classical: τ_max = {t}"));
        }
    }
    let mf = &s.model_following;
    if mf.k.iter().any(|v| !v.is_finite()) {
        return Err("model following: non-finite LQR gain".into());
    }
    let nx = sys.a.nrows();
    let a_sf = &sys.a - &sys.b * mf.k.columns(0, nx);
    check_poles_plus_one(
        "model-following state feedback",
        &mf.state_feedback_poles,
        &a_sf,
    )?;
    let a_obs = &sys.a - &mf.kalman_gain * &s.plant.g.c;
    check_poles("LTR observer", &mf.observer_poles, &a_obs)?;
    for rb in [&mf.robustness, &mf.robustness_state_feedback] {
        if rb.sigma_min.iter().any(|v| v.is_nan()) || rb.sigma_min_min.is_nan() {
            return Err("model following: σ_min NaN".into());
        }
        if let Some(t) = rb.tau_max_s {
            if !(t.is_finite() && t >= 0.0) {
                return Err(format!("model following: τ_max = {t}"));
            }
        }
    }
    Ok(())
}

fn run_case(case: &Case) -> Outcome {
    let inputs: DesignInputs = match case.flags.inputs() {
        Ok(i) => i,
        Err(e) => {
            let msg = e.to_string();
            return if msg.starts_with("--") {
                Outcome::Refused
            } else {
                Outcome::Finding(format!("a refused flag is not named: {msg}"))
            };
        }
    };
    let model = match Model::from_toml_str(&case.text, "fuzz.toml") {
        Ok(m) => m,
        Err(e) => {
            let msg = e.to_string();
            return if msg.starts_with("model fuzz.toml: ") && !e.field.is_empty() {
                Outcome::Refused
            } else {
                Outcome::Finding(format!("model error without origin/field: {msg}"))
            };
        }
    };
    match run(&model, &inputs) {
        Err(e) => {
            let msg = e.to_string();
            if msg.trim().is_empty() {
                Outcome::Finding("empty error message".into())
            } else {
                Outcome::Refused
            }
        }
        Ok(studio) => match check_design(&studio) {
            Ok(()) => Outcome::Designed,
            Err(f) => Outcome::Finding(f),
        },
    }
}

/// Runs `case` on its own thread; `Err` on a panic or when it exceeds `limit`.
fn run_guarded(case: &Case, limit: Duration) -> Result<Outcome, String> {
    let (tx, rx) = mpsc::channel();
    let c = case.clone();
    let handle = std::thread::Builder::new()
        .name("fuzz case".into())
        .spawn(move || {
            let _ = tx.send(run_case(&c));
        })
        .map_err(|e| format!("spawn: {e}"))?;
    match rx.recv_timeout(limit) {
        Ok(o) => {
            let _ = handle.join();
            Ok(o)
        }
        Err(mpsc::RecvTimeoutError::Disconnected) => Err("panic".into()),
        Err(mpsc::RecvTimeoutError::Timeout) => Err(format!("no answer within {limit:?} (hang)")),
    }
}

#[derive(Default, Debug)]
struct Tally {
    cases: usize,
    refused: usize,
    designed: usize,
    findings: Vec<String>,
}

fn run_worker(seed: u64, cases: usize, limit: Duration, deadline: Option<Instant>) -> Tally {
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &bytes);
    let mut runner = TestRunner::new_with_rng(Config::default(), rng);
    let mut t = Tally::default();
    for i in 0..cases {
        if deadline.is_some_and(|d| Instant::now() >= d) {
            break;
        }
        let case = generate(&mut runner);
        t.cases += 1;
        match run_guarded(&case, limit) {
            Ok(Outcome::Refused) => t.refused += 1,
            Ok(Outcome::Designed) => t.designed += 1,
            Ok(Outcome::Finding(f)) => t.findings.push(describe(seed, i, &case, &f)),
            Err(f) => {
                t.findings.push(describe(seed, i, &case, &f));
                if f.contains("hang") {
                    break; // the hung thread keeps its core; stop this worker
                }
            }
        }
    }
    t
}

fn describe(seed: u64, i: usize, case: &Case, finding: &str) -> String {
    format!(
        "seed {seed} case {i} ({}, base {}, flags {}): {finding}\n--- text ---\n{}\n---",
        case.kind,
        case.base,
        case.flags.given(),
        case.text
    )
}

#[test]
fn fuzz_model_text_and_design_inputs() {
    let cases: usize = std::env::var("AEROSERVO_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_CASES);
    let seed: u64 = std::env::var("AEROSERVO_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5eed_ae70);
    let workers = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .clamp(1, 8)
        .min(cases.max(1));
    let limit = Duration::from_secs(60);
    let t0 = Instant::now();
    // An optional wall-clock budget (the count reached is printed).
    let deadline = std::env::var("AEROSERVO_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
        .map(|s| t0 + Duration::from_secs(s));
    let tallies: Vec<Tally> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                let n = cases / workers + usize::from(w < cases % workers);
                s.spawn(move || run_worker(seed.wrapping_add(w as u64), n, limit, deadline))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut total = Tally::default();
    for t in tallies {
        total.cases += t.cases;
        total.refused += t.refused;
        total.designed += t.designed;
        total.findings.extend(t.findings);
    }
    println!(
        "fuzz: {} cases in {:.1} s ({} workers, seed {seed}): {} refused with a message, {} \
         designed and cross-checked, {} findings",
        total.cases,
        t0.elapsed().as_secs_f64(),
        workers,
        total.refused,
        total.designed,
        total.findings.len()
    );
    for f in total.findings.iter().take(20) {
        println!("FINDING {f}");
    }
    assert!(
        total.findings.is_empty(),
        "{} findings (first above)",
        total.findings.len()
    );
}

#[test]
fn mutations_produce_what_they_claim() {
    let spans = number_spans("A = [[-0.517, 3.85e-2], [1_0, x1]]\nname = \"q2\"");
    let text = "A = [[-0.517, 3.85e-2], [1_0, x1]]\nname = \"q2\"";
    let toks: Vec<&str> = spans.iter().map(|&(s, e)| &text[s..e]).collect();
    assert_eq!(toks, ["-0.517", "3.85e-2", "1_0"]);
}

/// The finding of the release fuzz run of issue 11, kept as a regression test: hf_mode_850
/// (a bending mode at 850 rad/s) with k11 = −9.05e5, near its stability limit. The closed
/// loop's realization is then ≈ 4e4× stiffer than the loop's (‖A_T‖ ≈ 2.9e10), and σ_min at
/// 0.01 rad/s taken from it was 7e-6 off a 60-digit value; σ now comes from the loop's
/// realization (agreeing with a 60-digit value to 1e-9), and such a sweep is not
/// called certified.
#[test]
fn stiff_closed_loop_finding_hf_mode_850() {
    let f = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/models/hf_mode_850.toml");
    let model = Model::load(std::path::Path::new(f)).expect("model");
    let mut inputs = DesignInputs::default();
    inputs.classical.k11 = -9.05e5;
    let s = run(&model, &inputs).expect("design");
    check_design(&s).expect("design agrees with the second path");
    let cl = &s.classical;
    let ev = aeroservo::core::lti::robustness::LoopEvaluator::new(&cl.loop_ss);
    assert!(ev.samples_from_loop(), "the stiff closed loop is detected");
    assert!(
        !cl.robustness.certified,
        "a loop-sampled sweep is not certified"
    );
    let got = ev.sigma(0.01).expect("σ(0.01)");
    // tests/reference/stiff_sigma.py: the same loop in 60-digit mpmath.
    let want = 0.078_466_349_095_591_38;
    assert!(
        (got - want).abs() <= 1e-9 * want,
        "σ_min(0.01 rad/s) = {got}, direct {want}"
    );
}
