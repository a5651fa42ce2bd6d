//! The dense O(n³) kernels of `core::lti` (eigenvalues/eigenvectors, transmission zeros,
//! Bartels–Stewart Lyapunov, CARE) against stored numpy/scipy values and by their invariants.
//!
//! Reference: `tests/reference/kernels.json`, made by `tests/reference/kernels.py` (numpy
//! 2.4.6, scipy 1.17.1; see its docstring). The random matrices are regenerated here by the same
//! xorshift64 generator (bit-identical doubles), so only the results are stored. The 300-state
//! cases are `#[ignore]`d in the debug test command; run them with
//! `cargo test --release --test kernels -- --include-ignored`.

use aeroservo::core::design::model::Model;
use aeroservo::core::design::pipeline::DesignInputs;
use aeroservo::core::lti::eigen::Eigen;
use aeroservo::core::lti::linalg::{eig, to_complex, CMatrix, C64};
use aeroservo::core::lti::riccati::{care, kalman, lyapunov, RiccatiError};
use aeroservo::core::lti::statespace::{FreqEvaluator, StateSpace};
use aeroservo::core::lti::zeros::{rosenbrock_rank_drop, transmission_zeros};
use aeroservo::report::{DesignChoice, Report};
use nalgebra::DMatrix;
use serde_json::Value;

const REFERENCE: &str = include_str!("reference/kernels.json");

fn reference() -> Value {
    serde_json::from_str(REFERENCE).expect("tests/reference/kernels.json")
}

/// xorshift64 in [−1, 1), as `Rng` in tests/reference/kernels.py.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    /// Column-major fill (as the python script's `mat`).
    fn mat(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        let v: Vec<f64> = (0..r * c).map(|_| self.next()).collect();
        DMatrix::from_vec(r, c, v)
    }
}

type CareProblem = (
    Rng,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
);

fn care_problem(n: usize, m: usize) -> CareProblem {
    let mut rng = Rng(0x5DEECE66D ^ (n as u64 * 7919 + m as u64));
    let a = rng.mat(n, n) * (1.5 / (n as f64).sqrt()) - DMatrix::identity(n, n) * 0.8;
    let b = rng.mat(n, m);
    let l = rng.mat(n + m, n + m);
    let joint = &l * l.transpose() / (n + m) as f64 + DMatrix::identity(n + m, n + m) * 0.1;
    let q = joint.view((0, 0), (n, n)).into_owned();
    let r = joint.view((n, n), (m, m)).into_owned();
    let nn = joint.view((0, n), (n, m)).into_owned();
    (rng, a, b, q, r, nn)
}

fn cplx_list(v: &Value) -> Vec<C64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|z| C64::new(z[0].as_f64().unwrap(), z[1].as_f64().unwrap()))
        .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

/// Every reference value has one of ours within `tol·scale` (one-to-one by greedy matching).
fn assert_same_set(ours: &[C64], want: &[C64], tol: f64, scale: f64, what: &str) {
    assert_eq!(ours.len(), want.len(), "{what}: count");
    let mut used = vec![false; ours.len()];
    for w in want {
        let (k, d) = ours
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .map(|(k, o)| (k, (o - w).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap();
        assert!(
            d <= tol * scale.max(w.norm()),
            "{what}: reference {w} nearest ours at distance {d:e}"
        );
        used[k] = true;
    }
}

fn eig_case(n: usize) {
    let r = reference();
    let case = r["eig"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["n"] == n)
        .unwrap();
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ n as u64);
    let a = rng.mat(n, n) * (2.0 / (n as f64).sqrt());
    let want = cplx_list(&case["values"]);
    let what = format!("eig n = {n} (numpy.linalg.eigvals)");
    assert_same_set(&eig(&a).unwrap(), &want, 1e-10, 1.0, &what);
    let e = Eigen::new(&a).unwrap();
    assert_same_set(e.values(), &want, 1e-10, 1.0, &format!("{what}, Eigen"));
    // A·V = V·Λ and V⁻¹·A·V = Λ.
    let (ac, v) = (to_complex(&a), e.vectors());
    let mut res = &ac * v;
    for (j, lam) in e.values().iter().enumerate() {
        for i in 0..n {
            res[(i, j)] -= v[(i, j)] * lam;
        }
    }
    assert!(
        res.norm() <= 1e-12 * n as f64 * a.norm(),
        "{what}: ‖AV − VΛ‖ {:e}",
        res.norm()
    );
    let w = e.inverse_vectors().unwrap();
    let lam = &w * &ac * v;
    let mut off = lam.clone();
    for (j, l) in e.values().iter().enumerate() {
        off[(j, j)] -= l;
    }
    assert!(
        off.norm() <= 1e-9 * a.norm(),
        "{what}: ‖V⁻¹AV − Λ‖ {:e}",
        off.norm()
    );
    // Conjugate pairs exact, adjacent.
    let vals = e.values();
    let mut k = 0;
    while k < n {
        if vals[k].im != 0.0 {
            assert_eq!(vals[k + 1], vals[k].conj(), "{what}: pair at {k}");
            for i in 0..n {
                assert_eq!(v[(i, k + 1)], v[(i, k)].conj());
            }
            k += 2;
        } else {
            k += 1;
        }
    }
}

#[test]
fn eigenvalues_and_vectors_match_numpy() {
    for n in [4, 24, 96] {
        eig_case(n);
    }
}

#[test]
#[ignore = "300 states: run in release (--include-ignored)"]
fn eigenvalues_and_vectors_match_numpy_300() {
    eig_case(300);
}

/// Issue 11, item 6: the Eq. 33 approximation's 6th-degree even polynomial at k22 = 0,
/// k11 = −0.12 made the Francis QR cycle ("no convergence for a 6×6 matrix").
#[test]
fn eq33_case_of_issue_11_is_computed() {
    let model = Model::elastic_transport();
    let mut inputs = DesignInputs::default();
    inputs.classical.k22 = 0.0;
    inputs.classical.k11 = -0.12;
    let r = Report::compute(&model, &inputs, DesignChoice::Classical)
        .unwrap_or_else(|e| panic!("report --design classical --k22 0 --k11 -0.12: {e}"));
    assert!(r.classical.is_some());
}

fn care_case(n: usize, m: usize) {
    let r = reference();
    let case = r["care"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["n"] == n)
        .unwrap();
    let (mut rng, a, b, q, rr, nn) = care_problem(n, m);
    let what = format!("CARE n = {n}, m = {m} (scipy solve_continuous_are, s = N)");
    let sol = care(&a, &b, &q, &rr, Some(&nn)).unwrap_or_else(|e| panic!("{what}: {e}"));
    let k_ref = DMatrix::from_fn(m, n, |i, j| case["gain"][i][j].as_f64().unwrap());
    let ek = (&sol.gain - &k_ref).norm() / k_ref.norm();
    assert!(ek <= 1e-8, "{what}: gain rel err {ek:e}");
    assert!(
        rel(sol.x.norm(), case["x_fro"].as_f64().unwrap()) <= 1e-8,
        "{what}: ‖X‖"
    );
    assert!(
        rel(sol.x[(0, 0)], case["x00"].as_f64().unwrap()) <= 1e-8,
        "{what}: X[0,0]"
    );
    // Riccati residual in its original form.
    let xbn = &sol.x * &b + &nn;
    let quad = &xbn * rr.clone().try_inverse().unwrap() * xbn.transpose();
    let atx = a.transpose() * &sol.x;
    let res = (&atx + atx.transpose() - &quad + &q).norm();
    let relres = res / (q.norm() + 2.0 * atx.norm() + quad.norm());
    assert!(relres <= 1e-11, "{what}: residual {relres:e}");
    assert!(sol.closed_loop_poles.iter().all(|p| p.re < 0.0));

    // Lyapunov (Bartels–Stewart) on a Hurwitz shift of A.
    let lcase = r["lyapunov"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["n"] == n)
        .unwrap();
    let shift = eig(&a)
        .unwrap()
        .iter()
        .fold(f64::NEG_INFINITY, |m, l| m.max(l.re))
        + 0.5;
    let f = &a - DMatrix::identity(n, n) * shift;
    let l = rng.mat(n, n);
    let s = &l * l.transpose() + DMatrix::identity(n, n);
    let x = lyapunov(&f, &s).unwrap();
    let what = format!("Lyapunov n = {n} (scipy solve_continuous_lyapunov)");
    assert!(
        rel(x.norm(), lcase["x_fro"].as_f64().unwrap()) <= 1e-9,
        "{what}: ‖X‖"
    );
    assert!(
        rel(x.trace(), lcase["trace"].as_f64().unwrap()) <= 1e-9,
        "{what}: trace"
    );
    let xl = lcase["x_last_first"].as_f64().unwrap();
    assert!(
        (x[(n - 1, 0)] - xl).abs() <= 1e-9 * x.norm(),
        "{what}: X[n−1,0]"
    );
    let ftx = f.transpose() * &x;
    let res = (&ftx + ftx.transpose() + &s).norm() / (s.norm() + 2.0 * ftx.norm());
    assert!(res <= 1e-13, "{what}: residual {res:e}");
}

#[test]
fn care_and_lyapunov_match_scipy() {
    for (n, m) in [(5, 2), (24, 2), (96, 3)] {
        care_case(n, m);
    }
}

#[test]
#[ignore = "301 states: run in release (--include-ignored)"]
fn care_and_lyapunov_match_scipy_301() {
    care_case(301, 4);
}

fn model(name: &str) -> Model {
    Model::load(std::path::Path::new(&format!("tests/models/{name}.toml"))).unwrap()
}

/// Issue 11, item 4: C_y·B of rank exactly 1, in generic coordinates (x = T z).
#[test]
fn zeros_with_rank_one_cb() {
    let r = reference();
    let case = &r["zeros_cb_rank1"];
    assert_eq!(case["cb_rank"], 1);
    let fb = model("cb_rank1").feedback_plant();
    let n = fb.n_states();
    let t = DMatrix::identity(n, n) + Rng(0xC0FFEE).mat(n, n) * 0.3;
    let ti = t.clone().try_inverse().unwrap();
    let (a, b, c) = (&ti * &fb.a * &t, &ti * &fb.b, &fb.c * &t);
    let d = DMatrix::zeros(2, 2);
    let z = transmission_zeros(&a, &b, &c, &d).unwrap();
    let want = cplx_list(&case["zeros"]);
    assert_same_set(&z, &want, 1e-9, 1.0, "rank-1 CB zeros (scipy pencil)");
    // The determinant's sign change brackets it (grid step 5e-5).
    let change = case["det_sign_changes"][0].as_f64().unwrap();
    assert!((z[0].re - change).abs() <= 5e-5);
    assert!(rosenbrock_rank_drop(&a, &b, &c, &d, z[0]) <= 1e-10);
}

#[test]
fn siso_zeros_of_large_models_match_scipy() {
    let r = reference();
    for case in r["zeros_siso"].as_array().unwrap() {
        let name = case["model"].as_str().unwrap();
        let sys = model(name).feedback_plant();
        let (i, j) = (
            case["output"].as_u64().unwrap() as usize,
            case["input"].as_u64().unwrap() as usize,
        );
        let sub = sys.select(&[i], &[j]);
        let z = sub.zeros().unwrap();
        let want = cplx_list(&case["zeros"]);
        let what = format!("{name} channel y{i}/u{j} zeros (scipy pencil)");
        assert_same_set(&z, &want, 1e-7, 1.0, &what);
        for zk in &z {
            let drop = rosenbrock_rank_drop(&sub.a, &sub.b, &sub.c, &sub.d, *zk);
            assert!(drop <= 1e-9, "{what}: {zk} rank drop {drop:e}");
        }
    }
}

/// Zeros with D ≠ 0 and of a non-minimal system: invariant under the input/output and state
/// transformations, and each makes the Rosenbrock matrix rank-deficient.
#[test]
fn zeros_with_feedthrough_and_decoupling_modes() {
    let mut rng = Rng(77);
    for (n, m) in [(6usize, 1usize), (9, 2), (14, 3)] {
        let a = rng.mat(n, n) - DMatrix::identity(n, n) * 2.0;
        let b = rng.mat(n, m);
        let c = rng.mat(m, n);
        let d = rng.mat(m, m) * 0.5;
        let z = transmission_zeros(&a, &b, &c, &d).unwrap();
        assert_eq!(z.len(), n, "D invertible: n finite zeros");
        // Independent: eig(A − B D⁻¹ C).
        let want = eig(&(&a - &b * d.clone().try_inverse().unwrap() * &c)).unwrap();
        assert_same_set(&z, &want, 1e-9, 1.0, "D ≠ 0 zeros vs eig(A − BD⁻¹C)");
        for zk in &z {
            assert!(rosenbrock_rank_drop(&a, &b, &c, &d, *zk) <= 1e-10);
        }
    }
    // Uncontrollable mode at −7 (decoupled state): an invariant zero.
    let a = DMatrix::from_row_slice(3, 3, &[-1.0, 1.0, 0.0, 0.0, -2.0, 0.0, 0.0, 0.0, -7.0]);
    let b = DMatrix::from_row_slice(3, 1, &[0.0, 1.0, 0.0]);
    let c = DMatrix::from_row_slice(1, 3, &[1.0, 0.5, 1.0]);
    let z = transmission_zeros(&a, &b, &c, &DMatrix::zeros(1, 1)).unwrap();
    // G = (0.5 s + 1.5)/((s+1)(s+2)) plus the decoupled mode: zeros −3 and −7.
    assert_same_set(
        &z,
        &[C64::new(-3.0, 0.0), C64::new(-7.0, 0.0)],
        1e-12,
        1.0,
        "non-minimal",
    );
}

/// Issue 11, item 11: an unstable mode the measurements cannot see is "(A, C) not detectable".
#[test]
fn undetectable_mode_is_named_by_the_kalman_filter() {
    let a = DMatrix::from_row_slice(3, 3, &[0.5, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, -2.0, -0.3]);
    let c = DMatrix::from_row_slice(1, 3, &[0.0, 1.0, 0.0]);
    let err = kalman(&a, &c, &DMatrix::identity(3, 3), &DMatrix::identity(1, 1)).unwrap_err();
    assert!(matches!(err, RiccatiError::NotDetectable { .. }), "{err}");
    assert!(
        err.to_string().contains("(A, C) is not detectable"),
        "{err}"
    );
}

/// The modal form (from the eigenvectors) serves a 96-state sweep and agrees with the
/// Hessenberg evaluation.
#[test]
fn modal_form_of_a_96_state_model() {
    let sys: StateSpace = model("elastic_transport_96").feedback_plant();
    let ev = FreqEvaluator::new_sweep(&sys);
    assert!(ev.is_modal(), "modal form rejected on the 96-state model");
    let hess = ev.hessenberg_only();
    let mut worst = 0.0f64;
    for k in 0..200 {
        let w = 10f64.powf(-2.0 + 5.0 * k as f64 / 199.0);
        let s = C64::new(0.0, w);
        let (g1, g2): (CMatrix, CMatrix) = (ev.eval(s).unwrap(), hess.eval(s).unwrap());
        let scale = g2.iter().fold(0.0f64, |m, v| m.max(v.norm()));
        let err = g1
            .iter()
            .zip(g2.iter())
            .fold(0.0f64, |m, (x, y)| m.max((x - y).norm()));
        worst = worst.max(err / scale);
    }
    assert!(worst <= 1e-10, "modal vs Hessenberg {worst:e}");
}

/// The 96-state LTR loop `K(s)G(s)` (192 states, Kalman gains ≈ 2e6) evaluates block by block
/// (the whole's modal form is refused: 4e-8 off at 0.08 rad/s) and matches 40-digit values.
///
/// Reference: mpmath 1.3 at 40 digits, `C_k(sI − A_k)⁻¹B_k · C_fb(sI − A)⁻¹B` by LU solves of
/// the two blocks, from the matrices of `aeroservo export --model
/// tests/models/elastic_transport_96.toml --design model-following --format npz` (the default
/// ρ and q); entries column-major.
#[test]
fn ltr_loop_of_the_96_state_model_evaluates_block_by_block() {
    use aeroservo::core::design::model_following::{ltr, mf_loop, MfProblem};
    use aeroservo::core::design::plant::PlantAnalysis;
    let m = model("elastic_transport_96");
    let plant = PlantAnalysis::new(&m).unwrap();
    let params = DesignInputs::default().mf;
    let pr = MfProblem::new(&plant, &m.followed_plant().c, &params).unwrap();
    let lqr = pr.solve(params.rho).unwrap();
    let lp = mf_loop(&plant, &m.outputs, &pr, &lqr).unwrap();
    let l = ltr(&plant, &lp.kx, params.ltr_q, params.cancel_tol).unwrap();
    let ltr_loop = plant.g.series(&l.compensator.ss).unwrap();
    assert_eq!(ltr_loop.n_states(), 192);
    let ev = FreqEvaluator::new_sweep(&ltr_loop);
    assert_eq!(ev.form(), "cascade");
    let cases: [(f64, [C64; 4]); 2] = [
        (
            7.999405298454171e-2,
            [
                C64::new(-0.11413227840951866, 0.008141599507648664),
                C64::new(-0.03772180547205492, -0.003753969461642094),
                C64::new(0.08161925326672005, -0.00310940562573772),
                C64::new(-0.0022580659470587336, 0.0032722949762866585),
            ],
        ),
        (
            1.2732112561127094,
            [
                C64::new(-0.005163591066550872, 0.042705410728936674),
                C64::new(-0.1233247507882857, 0.010384378000988896),
                C64::new(0.012821789556274981, -0.00201434140130361),
                C64::new(0.05116312233528948, 0.015008658296398856),
            ],
        ),
    ];
    for (w, want) in cases {
        let got = ev.eval(C64::new(0.0, w)).unwrap();
        let scale = want.iter().fold(0.0f64, |a, v| a.max(v.norm()));
        let err = got
            .iter()
            .zip(want.iter())
            .fold(0.0f64, |a, (x, y)| a.max((x - y).norm()))
            / scale;
        assert!(err <= 1e-10, "ω = {w}: {err:e}");
    }
}
