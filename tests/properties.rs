//! Property tests (proptest) of the core's invariants on random systems:
//! transmission zeros drop the rank of the Rosenbrock matrix; the Hessenberg frequency
//! response equals a direct complex solve; closed-loop poles are the zeros of
//! det(I + KG)·det(sI − A) (φ_cl); root-locus points solve den + k·num = 0; polynomial roots
//! reproduce the polynomial.

use aeroservo::core::lti::linalg::{eig, singular_values_real, to_complex, C64};
use aeroservo::core::lti::poly::Poly;
use aeroservo::core::lti::rlocus::root_locus;
use aeroservo::core::lti::statespace::{det, FreqEvaluator, StateSpace};
use aeroservo::core::lti::zeros::{rosenbrock_rank_drop, transmission_zeros};
use nalgebra::DMatrix;
use proptest::prelude::*;

fn mat(r: usize, c: usize) -> impl Strategy<Value = DMatrix<f64>> {
    prop::collection::vec(-3.0f64..3.0, r * c).prop_map(move |v| DMatrix::from_row_slice(r, c, &v))
}

/// A random system with n states, m inputs = m outputs, A shifted to be stable.
fn system() -> impl Strategy<Value = StateSpace> {
    (1usize..6, 1usize..3).prop_flat_map(|(n, m)| {
        let m = m.min(n);
        (mat(n, n), mat(n, m), mat(m, n)).prop_map(move |(a, b, c)| {
            let a = a - DMatrix::identity(n, n) * 4.0;
            StateSpace::new(a, b, c, None).expect("valid")
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, .. ProptestConfig::default() })]

    #[test]
    fn zeros_drop_the_rosenbrock_rank(sys in system()) {
        let cb = &sys.c * &sys.b;
        let sv = singular_values_real(&cb).unwrap();
        // generic case: CB well conditioned ⇒ exactly n − m finite zeros
        prop_assume!(sv[sv.len() - 1] > 1e-3 * sv[0].max(1e-12));
        let z = transmission_zeros(&sys.a, &sys.b, &sys.c, &sys.d).unwrap();
        prop_assert_eq!(z.len(), sys.n_states() - sys.n_inputs());
        for zi in &z {
            // scale-aware: relative σ_min of the Rosenbrock matrix
            let drop = rosenbrock_rank_drop(&sys.a, &sys.b, &sys.c, &sys.d, *zi);
            prop_assert!(drop < 1e-8 * (1.0 + zi.norm()), "zero {} drop {}", zi, drop);
        }
    }

    #[test]
    fn hessenberg_response_matches_direct_solve(sys in system(), w in 0.01f64..100.0) {
        let s = C64::new(0.0, w);
        let ev = FreqEvaluator::new(&sys);
        let g = ev.eval(s).unwrap();
        let n = sys.n_states();
        let m = to_complex(&sys.a) * C64::new(-1.0, 0.0) + DMatrix::<C64>::identity(n, n) * s;
        let x = m.lu().solve(&to_complex(&sys.b)).unwrap();
        let direct = to_complex(&sys.c) * x;
        let scale = 1.0 + direct.norm();
        prop_assert!((g - &direct).norm() <= 1e-10 * scale);
    }

    #[test]
    fn closed_loop_poles_are_zeros_of_det_i_plus_kg(sys in system(), kv in prop::collection::vec(-1.0f64..1.0, 4), w in 0.1f64..10.0) {
        let m = sys.n_inputs();
        let k = DMatrix::from_fn(m, m, |i, j| kv[i * 2 + j]);
        let acl = &sys.a - &sys.b * &k * &sys.c;
        let cl_poles = eig(&acl).unwrap();
        let ol_poles = eig(&sys.a).unwrap();
        let phi_cl = Poly::from_roots(1.0, &cl_poles);
        let phi_ol = Poly::from_roots(1.0, &ol_poles);
        // det(I + K G(s))·φ_ol(s) = φ_cl(s) at a test point s
        let s = C64::new(0.3, w);
        let g = FreqEvaluator::new(&sys).eval(s).unwrap();
        let ikg = DMatrix::<C64>::identity(m, m) + to_complex(&k) * g;
        let lhs = det(&ikg) * phi_ol.eval(s);
        let rhs = phi_cl.eval(s);
        prop_assert!((lhs - rhs).norm() <= 1e-8 * (1.0 + rhs.norm()), "{} vs {}", lhs, rhs);
    }

    #[test]
    fn polynomial_roots_reproduce_the_polynomial(re in prop::collection::vec(-5.0f64..5.0, 1..4), im in prop::collection::vec(0.05f64..8.0, 1..4), gain in 0.1f64..10.0) {
        let mut roots = Vec::new();
        for r in &re { roots.push(C64::new(*r, 0.0)); }
        for (k, i) in im.iter().enumerate() {
            let r = C64::new(-0.1 * (k as f64 + 1.0), *i);
            roots.push(r);
            roots.push(r.conj());
        }
        let p = Poly::from_roots(gain, &roots);
        let got = p.roots().unwrap();
        prop_assert_eq!(got.len(), roots.len());
        let q = Poly::from_roots(gain, &got);
        for (a, b) in p.coeffs.iter().zip(&q.coeffs) {
            prop_assert!((a - b).abs() <= 1e-8 * (1.0 + a.abs()));
        }
    }

    /// The warm-started Aberth sweep (with its conjugate-pair fast path and early stop) against
    /// the companion-matrix roots at every gain, through breakaways (real denominators with
    /// complex pairs, gains crossing real-axis meetings). Tolerance 1e-7 relative.
    #[test]
    fn warm_started_locus_roots_match_companion_roots(dr in prop::collection::vec(-3.0f64..-0.1, 1..3), dp in prop::collection::vec((-1.0f64..-0.02, 0.3f64..8.0), 1..3), nr in prop::collection::vec(-4.0f64..4.0, 0..3), kmax in 0.5f64..50.0) {
        let mut droots: Vec<C64> = dr.iter().map(|r| C64::new(*r, 0.0)).collect();
        for (re, im) in &dp {
            droots.push(C64::new(*re, *im));
            droots.push(C64::new(*re, -*im));
        }
        let nroots: Vec<C64> = nr.iter().map(|r| C64::new(*r, 0.0)).collect();
        let den = Poly::from_roots(1.0, &droots);
        let num = Poly::from_roots(1.0, &nroots);
        let gains: Vec<f64> = (0..200).map(|k| kmax * k as f64 / 199.0).collect();
        let got = aeroservo::core::lti::rlocus::roots_at_gains(&den, &num, &gains).unwrap();
        for (k, roots) in gains.iter().zip(&got) {
            let p = den.add_scaled(&num, *k);
            let want = p.roots().unwrap();
            let matched = aeroservo::core::lti::poly::match_to(&want, roots.clone());
            let scale = want.iter().fold(1.0f64, |a, r| a.max(r.norm()));
            for (a, b) in matched.iter().zip(&want) {
                // Near a double root (breakaway) both methods are accurate only to ~√ε.
                let tol = 1e-7 * scale + 1e-6 * scale * want.iter().filter(|w| (*w - b).norm() < 1e-3 * scale).count().saturating_sub(1) as f64;
                prop_assert!((a - b).norm() <= tol, "k = {}: {} vs {}", k, a, b);
            }
        }
    }

    #[test]
    fn locus_points_solve_the_characteristic_equation(dr in prop::collection::vec(-3.0f64..-0.1, 2..5), nr in prop::collection::vec(-4.0f64..-0.1, 0..2), kmax in 0.5f64..20.0) {
        let droots: Vec<C64> = dr.iter().map(|r| C64::new(*r, 0.0)).collect();
        let nroots: Vec<C64> = nr.iter().map(|r| C64::new(*r, 0.0)).collect();
        let den = Poly::from_roots(1.0, &droots);
        let num = Poly::from_roots(1.0, &nroots);
        let rl = root_locus("k", &den, &num, (0.0, kmax), kmax * 0.5).unwrap();
        for (j, &k) in rl.gains.iter().enumerate() {
            let p = den.add_scaled(&num, k);
            let scale: f64 = p.coeffs.iter().map(|c| c.abs()).sum();
            for b in &rl.branches {
                let r = b[j];
                let rel = p.eval(r).norm() / (scale * (1.0 + r.norm()).powi(p.degree() as i32));
                prop_assert!(rel < 1e-9, "k = {} root {} residual {}", k, r, rel);
            }
        }
    }
}

/// The ρ locus by the symmetric root locus (the studio's method) against 100 warm-started LQR
/// solves (the reference), on both shipped models and several weights. Source of the identity:
/// Kalman's return difference (src/core/symmetric_locus.rs); tolerance 1e-8 relative.
#[test]
fn symmetric_rho_locus_matches_riccati_solves() {
    use aeroservo::core::design::model::Model;
    use aeroservo::core::design::model_following::{MfParams, MfProblem};
    use aeroservo::core::design::plant::PlantAnalysis;
    use std::path::Path;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models");
    let models = [
        Model::elastic_transport(),
        Model::load(&root.join("elastic_transport_derivatives.toml")).expect("model"),
    ];
    for model in &models {
        let plant = PlantAnalysis::new(model).expect("plant");
        for q_weights in [[1.0, 1.0], [10.0, 0.1], [0.05, 3.0]] {
            let params = MfParams {
                q_weights,
                ..MfParams::default()
            };
            let problem =
                MfProblem::new(&plant, &model.followed_plant().c, &params).expect("problem");
            let cur = problem.solve(params.rho).expect("lqr");
            let fast = problem
                .rho_locus_symmetric(params.rho_range, params.rho_points, &cur, params.rho)
                .expect("symmetric locus");
            // The checked method takes the symmetric locus here (its check passes).
            let used = problem
                .rho_locus(params.rho_range, params.rho_points, &cur, params.rho)
                .expect("locus");
            assert_eq!(used, fast);
            let slow = problem
                .rho_locus_riccati(params.rho_range, params.rho_points, &cur, params.rho)
                .expect("reference");
            assert_eq!(fast.values, slow.values);
            assert_eq!(fast.branches.len(), slow.branches.len());
            let column = |l: &aeroservo::core::lti::rlocus::ParametricLocus,
                          j: usize|
             -> Vec<C64> { l.branches.iter().map(|b| b[j]).collect() };
            let mut worst = 0.0f64;
            for j in 0..fast.values.len() {
                let want = column(&slow, j);
                let got = aeroservo::core::lti::poly::match_to(&want, column(&fast, j));
                for (f, s) in got.iter().zip(&want) {
                    worst = worst.max((f - s).norm() / s.norm().max(1.0));
                }
            }
            eprintln!("{}: Q = {q_weights:?}: worst {worst:.2e}", model.name);
            assert!(
                worst <= 1e-8,
                "{}: Q = {q_weights:?}: worst relative difference {worst:.3e}",
                model.name
            );
        }
    }
}
