//! Large models (24, 48, 96, 300 states: `tests/models/elastic_transport_{24,48,96}.toml`,
//! `bench/models/elastic_transport_300.toml`) against the independent numpy/scipy reference
//! `tests/reference/elastic_transport_{N}.json` (`tests/reference/reference.py`; layout in
//! tests/reference/README.md).
//!
//! Tolerances (the agreement targets): closed-loop and state-feedback poles 1e-8
//! relative (`|Δs| ≤ 1e-8·max(|s|, 1)`, as sets), LQR gains 1e-8 relative to max|K|, σ_min and
//! τ_max 1e-6 relative. The root loci (state-space continuation, no polynomial) are checked
//! against direct eigenvalue solves at sampled gains (1e-8 relative) and end at the reference
//! closed-loop poles.

use aeroservo::core::design::classical::{design_classical, ClassicalDesign};
use aeroservo::core::design::model::Model;
use aeroservo::core::design::model_following::{design_model_following, MfDesign};
use aeroservo::core::design::pipeline::DesignInputs;
use aeroservo::core::design::plant::PlantAnalysis;
use aeroservo::core::lti::linalg::{eig, C64};
use aeroservo::core::lti::poly::match_to;
use aeroservo::core::lti::robustness::Robustness;
use serde_json::Value;

fn load(n: usize) -> (Model, Value) {
    let root = env!("CARGO_MANIFEST_DIR");
    let path = if n == 300 {
        format!("{root}/bench/models/elastic_transport_{n}.toml")
    } else {
        format!("{root}/tests/models/elastic_transport_{n}.toml")
    };
    let model = Model::load(std::path::Path::new(&path)).expect("model");
    let text =
        std::fs::read_to_string(format!("{root}/tests/reference/elastic_transport_{n}.json"))
            .expect("reference");
    (model, serde_json::from_str(&text).expect("JSON"))
}

fn cplx(v: &Value) -> Vec<C64> {
    v.as_array()
        .expect("list")
        .iter()
        .map(|z| C64::new(z[0].as_f64().unwrap(), z[1].as_f64().unwrap()))
        .collect()
}

fn case<'a>(r: &'a Value, name: &str) -> &'a Value {
    r["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("case {name}"))
}

fn same_set(ours: &[C64], want: &[C64], tol: f64, what: &str) {
    assert_eq!(ours.len(), want.len(), "{what}: count");
    let got = match_to(want, ours.to_vec());
    for (g, w) in got.iter().zip(want) {
        assert!(
            (g - w).norm() <= tol * w.norm().max(1.0),
            "{what}: {g} vs reference {w}"
        );
    }
}

fn close(ours: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (ours - want).abs() <= tol * want.abs(),
        "{what}: {ours} vs reference {want} (rel {:.2e})",
        ((ours - want) / want).abs()
    );
}

fn robustness(r: &Robustness, want: &Value, what: &str) {
    close(
        r.sigma_min_min,
        want["sigma_min"].as_f64().unwrap(),
        1e-6,
        &format!("{what} σ_min"),
    );
    close(
        r.tau_max_s.expect("bounded τ_max"),
        want["tau_max_s"].as_f64().unwrap(),
        1e-6,
        &format!("{what} τ_max"),
    );
}

fn designs(model: &Model) -> (PlantAnalysis, ClassicalDesign, MfDesign) {
    let inp = DesignInputs::default();
    let plant = PlantAnalysis::new(model).expect("plant");
    let c = design_classical(
        &plant,
        &model.outputs,
        &inp.classical,
        &inp.ranges,
        &inp.sweep,
    )
    .expect("classical");
    let mf = design_model_following(
        &plant,
        &model.followed_plant().c,
        &model.outputs,
        &inp.mf,
        &inp.sweep,
    )
    .expect("model following");
    (plant, c, mf)
}

fn check(n: usize) {
    let (model, r) = load(n);
    let (plant, c, mf) = designs(&model);
    same_set(
        &plant.poles,
        &cplx(&r["open_loop_poles"]),
        1e-8,
        "open loop",
    );
    let cl = case(&r, "classical_paper");
    let want_cl = cplx(&cl["closed_loop_poles"]);
    same_set(
        &c.closed_loop_poles,
        &want_cl,
        1e-8,
        "classical closed loop",
    );
    // The k11 locus is the last closure: its current poles are the closed loop's.
    same_set(
        &c.locus_k11.current_poles,
        &want_cl,
        1e-8,
        "k11 locus at k11",
    );
    robustness(&c.robustness, cl, "classical");
    // Transfer-function gains are finite at every size (they overflowed beyond ~100 states).
    assert!(plant
        .transfer_functions
        .iter()
        .all(|t| t.zpk.gain.is_finite()));

    let m = case(&r, "model_following_paper");
    let k_ref: Vec<Vec<f64>> = m["lqr_gain"]
        .as_array()
        .unwrap()
        .iter()
        .map(|row| {
            row.as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        })
        .collect();
    let kmax = k_ref.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    for (i, row) in k_ref.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            assert!(
                (mf.k[(i, j)] - v).abs() <= 1e-8 * kmax,
                "LQR gain ({i}, {j}): {} vs reference {v}",
                mf.k[(i, j)]
            );
        }
    }
    same_set(
        &mf.state_feedback_poles,
        &cplx(&m["state_feedback_poles"]),
        1e-8,
        "state-feedback poles",
    );
    robustness(
        &mf.robustness_state_feedback,
        &m["robustness_state_feedback"],
        "model following (state feedback)",
    );
    robustness(&mf.robustness, &m["robustness"], "model following (LTR)");
}

/// Every traced locus point solves its closed-loop eigenvalue problem, checked at ~12 gains
/// per locus by a direct `eig(A − k·b·c)` (k22 locus: q′ → δC loop of the feedback plant).
fn check_k22_locus(n: usize) {
    let (model, _) = load(n);
    let (plant, c, _) = designs(&model);
    let l = &c.locus_k22;
    assert_eq!(l.branches.len(), n, "every pole has a branch");
    let g = &plant.g;
    let (b2, c2) = (g.b.column(1).into_owned(), g.c.row(1).into_owned());
    let stride = (l.gains.len() / 12).max(1);
    for idx in (0..l.gains.len()).step_by(stride) {
        let k = l.gains[idx];
        let want = eig(&(&g.a - &b2 * &c2 * k)).unwrap();
        let col: Vec<C64> = l.branches.iter().map(|b| b[idx]).collect();
        same_set(&col, &want, 1e-8, &format!("k22 locus at k22 = {k}"));
    }
    // Branches are continuous (each step moves a root ≤ 1 % of its scale, plus slack).
    for b in &l.branches {
        for w in b.windows(2) {
            assert!((w[1] - w[0]).norm() <= 0.05 * (1.0 + w[0].norm()), "{w:?}");
        }
    }
}

/// The ρ locus (modal return-difference continuation) against LQR solves at three ρ.
fn check_rho_locus(n: usize) {
    let (model, _) = load(n);
    let (plant, _, mf) = designs(&model);
    let inp = DesignInputs::default();
    let problem = aeroservo::core::design::model_following::MfProblem::new(
        &plant,
        &model.followed_plant().c,
        &inp.mf,
    )
    .unwrap();
    let l = &mf.rho_locus;
    assert_eq!(l.branches.len(), n + 1);
    for idx in [0, l.values.len() / 2, l.values.len() - 1] {
        let rho = l.values[idx];
        let want = problem.solve(rho).unwrap().closed_loop_poles;
        let col: Vec<C64> = l.branches.iter().map(|b| b[idx]).collect();
        same_set(&col, &want, 1e-8, &format!("ρ locus at ρ = {rho}"));
    }
}

#[test]
fn agrees_with_reference_24() {
    check(24);
}

#[test]
fn agrees_with_reference_48() {
    check(48);
}

#[test]
fn agrees_with_reference_96() {
    check(96);
}

#[test]
#[ignore = "300 states: ~1 min in a debug build; run with --ignored (or --release)"]
fn agrees_with_reference_300() {
    check(300);
}

#[test]
fn k22_locus_points_are_eigenvalues_24_48_96() {
    for n in [24, 48, 96] {
        check_k22_locus(n);
    }
}

#[test]
fn rho_locus_matches_riccati_24_48() {
    for n in [24, 48] {
        check_rho_locus(n);
    }
}

#[test]
fn models_above_the_states_limit_are_refused_naming_the_file() {
    use aeroservo::core::design::model::MAX_STATES;
    let n = MAX_STATES + 1;
    let states: Vec<String> = (0..n).map(|i| format!("\"x{i}\"")).collect();
    let text = format!(
        "name = \"too big\"\nstates = [{}]\ninputs = [\"u1\", \"u2\"]\noutputs = [\"y1\", \"y2\"]\n\
         feedback = [\"y1\", \"y2\"]\nfollowed = [\"y1\", \"y2\"]\nA = [[0.0]]\nB = [[0.0, 0.0]]\n\
         C = [[0.0], [0.0]]\n",
        states.join(", ")
    );
    let e = Model::from_toml_str(&text, "big_model.toml").unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("big_model.toml"), "{msg}");
    assert!(msg.contains(&format!("{n} states")), "{msg}");
    assert!(msg.contains(&MAX_STATES.to_string()), "{msg}");
}
