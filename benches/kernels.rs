//! Ad-hoc timing of the dense O(n³) kernels of `core::lti` (`cargo bench --bench kernels`):
//! eigenvalues (faer, the crate's routine, beside nalgebra's balanced Schur for comparison),
//! eigenvalues with eigenvectors, transmission zeros, Lyapunov (Bartels–Stewart) and CARE,
//! at n = 4, 8, 24, 96, 300. Prints the median time of each call per size.
//!
//! `cargo bench --bench kernels -- 4 24` limits the sizes; `KERNELS_BUDGET_S` sets the time
//! spent per cell (default 0.3 s).

use std::hint::black_box;
use std::time::Instant;

use aeroservo::core::lti::eigen::Eigen;
use aeroservo::core::lti::linalg::eig;
use aeroservo::core::lti::riccati::{care, lyapunov};
use aeroservo::core::lti::zeros::transmission_zeros;
use nalgebra::DMatrix;

/// xorshift64 uniform numbers in [−1, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn mat(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.next())
    }
}

/// Median seconds of `f` over repeated calls within the budget (at least 3 calls).
fn time<R>(budget_s: f64, mut f: impl FnMut() -> R) -> f64 {
    let mut t = Vec::new();
    let start = Instant::now();
    while t.len() < 3 || (start.elapsed().as_secs_f64() < budget_s && t.len() < 10_000) {
        let t0 = Instant::now();
        black_box(f());
        t.push(t0.elapsed().as_secs_f64());
    }
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn nalgebra_schur_eigenvalues(a: &DMatrix<f64>) -> Option<usize> {
    let mut m = a.clone();
    nalgebra::linalg::balancing::balance_parlett_reinsch(&mut m);
    let n = m.nrows();
    nalgebra::Schur::try_new(m, f64::EPSILON, 10_000 * n).map(|s| s.complex_eigenvalues().len())
}

fn fmt(t: f64) -> String {
    if t < 1e-3 {
        format!("{:9.2} µs", t * 1e6)
    } else if t < 1.0 {
        format!("{:9.3} ms", t * 1e3)
    } else {
        format!("{:9.3} s ", t)
    }
}

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![4, 8, 24, 96, 300]
    } else {
        sizes
    };
    let budget: f64 = std::env::var("KERNELS_BUDGET_S")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.3);
    println!(
        "{:>5} {:>13} {:>13} {:>13} {:>13} {:>13} {:>13}",
        "n", "eig faer", "eig nalgebra", "eig+vectors", "zeros 1×1", "lyapunov", "care"
    );
    for &n in &sizes {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ n as u64);
        let m = 2.min(n);
        // A stable, lightly damped random system (eigenvalues shifted into the left half plane).
        let a0 = rng.mat(n, n);
        let a = &a0 * (1.0 / (n as f64).sqrt()) - DMatrix::identity(n, n) * 1.2;
        let b = rng.mat(n, m);
        let c = rng.mat(1, n);
        let q = {
            let l = rng.mat(n, n);
            &l * l.transpose() / n as f64 + DMatrix::identity(n, n)
        };
        let r = DMatrix::identity(m, m);
        let t_faer = time(budget, || eig(&a).map(|v| v.len()));
        let t_nal = time(budget, || nalgebra_schur_eigenvalues(&a));
        let t_vec = time(budget, || Eigen::new(&a).map(|e| e.values().len()));
        let b1 = b.columns(0, 1).into_owned();
        let d1 = DMatrix::zeros(1, 1);
        let t_zer = time(budget, || {
            transmission_zeros(&a, &b1, &c, &d1).map(|z| z.len())
        });
        let slow_ok = n <= 32 || std::env::var("KERNELS_ALL").is_ok();
        let t_lyap = if slow_ok {
            time(budget, || lyapunov(&a, &q).map(|x| x[(0, 0)]))
        } else {
            f64::NAN
        };
        let t_care = if slow_ok {
            time(budget, || care(&a, &b, &q, &r, None).map(|s| s.x[(0, 0)]))
        } else {
            f64::NAN
        };
        println!(
            "{n:>5} {} {} {} {} {} {}",
            fmt(t_faer),
            fmt(t_nal),
            fmt(t_vec),
            fmt(t_zer),
            fmt(t_lyap),
            fmt(t_care)
        );
    }
}
