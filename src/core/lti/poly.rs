//! Real polynomials, their roots, and zero–pole–gain (ZPK) display.
//!
//! * Roots: eigenvalues of the balanced companion matrix (the method of MATLAB/numpy
//!   `roots`; Edelman & Murakami, *Math. Comp.* 64, 1995, show it is backward stable with
//!   balancing), each then polished by Newton's method on the original polynomial, keeping a
//!   step only when it lowers |p(z)|. Exact zero roots are split off first.
//! * Warm-started roots for parameter sweeps (root loci): the Aberth–Ehrlich simultaneous
//!   iteration (Aberth 1973; Bini 1996) started from the previous step's roots, which also
//!   keeps branches matched. It falls back to the companion method when it does not converge.
//! * Products from roots are formed in complex arithmetic and the (round-off) imaginary
//!   residue dropped, so conjugate-closed root sets give real polynomials.

use std::fmt;

use nalgebra::DMatrix;

use super::linalg::{clean_conjugates, eig, sort_roots, C64};
use crate::core::error::{numerical, CoreResult};

/// A real polynomial with coefficients in ascending powers: `c[0] + c[1]·s + c[2]·s² + …`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Poly {
    /// Coefficients, ascending powers; no trailing (highest-power) exact zeros.
    pub coeffs: Vec<f64>,
}

impl Poly {
    /// A polynomial from ascending coefficients; trailing exact zeros are removed.
    pub fn new(mut coeffs: Vec<f64>) -> Self {
        while coeffs.last() == Some(&0.0) {
            coeffs.pop();
        }
        Poly { coeffs }
    }

    /// The zero polynomial.
    pub fn zero() -> Self {
        Poly { coeffs: Vec::new() }
    }

    /// A constant polynomial.
    pub fn constant(c: f64) -> Self {
        Poly::new(vec![c])
    }

    /// `gain · Π (s − rᵢ)`; the roots should be conjugate-closed (the imaginary residue of the
    /// complex product is dropped).
    pub fn from_roots(gain: f64, roots: &[C64]) -> Self {
        let mut c = vec![C64::new(gain, 0.0)];
        for &r in roots {
            let mut next = vec![C64::new(0.0, 0.0); c.len() + 1];
            for (k, &ck) in c.iter().enumerate() {
                next[k + 1] += ck;
                next[k] -= ck * r;
            }
            c = next;
        }
        Poly::new(c.iter().map(|z| z.re).collect())
    }

    /// True for the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.coeffs.is_empty()
    }

    /// Degree (0 for constants and for the zero polynomial).
    pub fn degree(&self) -> usize {
        self.coeffs.len().saturating_sub(1)
    }

    /// Leading (highest-power) coefficient, 0 for the zero polynomial.
    pub fn leading(&self) -> f64 {
        self.coeffs.last().copied().unwrap_or(0.0)
    }

    /// Evaluates at a complex point (Horner).
    pub fn eval(&self, s: C64) -> C64 {
        let mut acc = C64::new(0.0, 0.0);
        for &c in self.coeffs.iter().rev() {
            acc = acc * s + c;
        }
        acc
    }

    /// Evaluates the polynomial and its derivative at `s` (Horner).
    pub fn eval_with_derivative(&self, s: C64) -> (C64, C64) {
        let mut p = C64::new(0.0, 0.0);
        let mut dp = C64::new(0.0, 0.0);
        for &c in self.coeffs.iter().rev() {
            dp = dp * s + p;
            p = p * s + c;
        }
        (p, dp)
    }

    /// Derivative.
    pub fn derivative(&self) -> Self {
        Poly::new(
            self.coeffs
                .iter()
                .enumerate()
                .skip(1)
                .map(|(k, &c)| k as f64 * c)
                .collect(),
        )
    }

    /// `p(−s)`.
    pub fn reflect(&self) -> Self {
        Poly::new(
            self.coeffs
                .iter()
                .enumerate()
                .map(|(k, &c)| if k % 2 == 1 { -c } else { c })
                .collect(),
        )
    }

    /// Multiplies by a scalar.
    pub fn scale(&self, k: f64) -> Self {
        Poly::new(self.coeffs.iter().map(|c| c * k).collect())
    }

    /// `self + k·other` without temporaries beyond the result.
    pub fn add_scaled(&self, other: &Poly, k: f64) -> Self {
        let n = self.coeffs.len().max(other.coeffs.len());
        let mut c = vec![0.0; n];
        for (i, v) in self.coeffs.iter().enumerate() {
            c[i] += v;
        }
        for (i, v) in other.coeffs.iter().enumerate() {
            c[i] += k * v;
        }
        Poly::new(c)
    }

    /// Product.
    pub fn mul(&self, other: &Poly) -> Self {
        if self.is_zero() || other.is_zero() {
            return Poly::zero();
        }
        let mut c = vec![0.0; self.coeffs.len() + other.coeffs.len() - 1];
        for (i, a) in self.coeffs.iter().enumerate() {
            for (j, b) in other.coeffs.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Poly::new(c)
    }

    /// Sum.
    pub fn add(&self, other: &Poly) -> Self {
        self.add_scaled(other, 1.0)
    }

    /// Difference.
    pub fn sub(&self, other: &Poly) -> Self {
        self.add_scaled(other, -1.0)
    }

    /// Drops leading coefficients that are negligible relative to the largest coefficient
    /// (|c| ≤ `rel_tol`·max|c|), e.g. after a cancellation of highest powers.
    pub fn trim_relative(&self, rel_tol: f64) -> Self {
        let m = self.coeffs.iter().fold(0.0f64, |a, c| a.max(c.abs()));
        let mut c = self.coeffs.clone();
        while let Some(&last) = c.last() {
            if last.abs() <= rel_tol * m {
                c.pop();
            } else {
                break;
            }
        }
        Poly::new(c)
    }

    /// All complex roots (companion matrix eigenvalues + Newton polishing), sorted by
    /// [`sort_roots`], conjugate pairs exact.
    pub fn roots(&self) -> CoreResult<Vec<C64>> {
        if self.coeffs.iter().any(|c| !c.is_finite()) {
            return Err(numerical("polynomial roots", "coefficients are not finite"));
        }
        let n = self.degree();
        if n == 0 {
            return Ok(Vec::new());
        }
        // Split off exact zero roots.
        let nz = self.coeffs.iter().take_while(|&&c| c == 0.0).count();
        let reduced = &self.coeffs[nz..];
        let m = reduced.len() - 1;
        let mut roots = vec![C64::new(0.0, 0.0); nz];
        if m > 0 {
            let lead = reduced[m];
            let mut comp = DMatrix::<f64>::zeros(m, m);
            for k in 0..m {
                comp[(0, k)] = -reduced[m - 1 - k] / lead;
            }
            for k in 1..m {
                comp[(k, k - 1)] = 1.0;
            }
            let mut r = eig(&comp)?;
            for z in r.iter_mut() {
                *z = self.polish(*z, 3);
            }
            roots.extend(r);
        }
        clean_conjugates(&mut roots);
        sort_roots(&mut roots);
        Ok(roots)
    }

    /// Newton polishing of one root; a step is kept only when it lowers |p|.
    pub fn polish(&self, mut z: C64, iterations: usize) -> C64 {
        let (mut pz, _) = self.eval_with_derivative(z);
        for _ in 0..iterations {
            let (p, dp) = self.eval_with_derivative(z);
            if dp.norm() == 0.0 || p.norm() == 0.0 {
                break;
            }
            let cand = z - p / dp;
            let pc = self.eval(cand);
            if pc.norm() < pz.norm() {
                z = cand;
                pz = pc;
            } else {
                break;
            }
        }
        z
    }

    /// Roots by Aberth–Ehrlich iteration started from `guess` (same count as the degree),
    /// returned in the order of the guesses (so branches stay matched in a sweep). Falls back to
    /// [`Poly::roots`] matched to the guesses if the iteration does not converge.
    pub fn roots_from(&self, guess: &[C64]) -> CoreResult<Vec<C64>> {
        let n = self.degree();
        if guess.len() != n || n == 0 {
            let r = self.roots()?;
            return Ok(match_to(guess, r));
        }
        match aberth_from(&self.coeffs, guess) {
            Some(z) => Ok(z),
            None => {
                let r = self.roots()?;
                Ok(match_to(guess, r))
            }
        }
    }
}

/// Relative Newton–Aberth correction below which the iteration stops.
pub const ABERTH_TOL: f64 = 1e-13;

/// Horner evaluation of `p` and `p′` at `z` on ascending coefficients.
#[inline]
fn horner2(coeffs: &[f64], z: C64) -> (C64, C64) {
    let mut p = C64::new(0.0, 0.0);
    let mut dp = C64::new(0.0, 0.0);
    for &c in coeffs.iter().rev() {
        dp = dp * z + p;
        p = p * z + c;
    }
    (p, dp)
}

/// The Aberth–Ehrlich iteration (Aberth 1973; Bini, *Numer. Algorithms* 13, 1996) on any
/// function given by its logarithmic derivative, Gauss–Seidel sweeps from `guess` (one root
/// per guess): `log_derivative(z)` is `P′(z)/P(z)`, or `None` where `P(z) = 0` exactly (the
/// root is then done). A root is done when its correction is below 1e-13 of `|z| + tiny`; or
/// below 1e-6 of it and, squared, below 1e-10 of the squared distance to the nearest other
/// root (the iteration converges cubically: the error left after that step is
/// ≈ h³·Σⱼ 1/|zᵢ − zⱼ|², far below the first rule's); or below 1e-9 and no longer shrinking
/// (the rounding floor of the evaluation); after
/// `max_sweeps` the roots are accepted when every remaining correction is below 1e-7
/// relative (a root stalled at a near-double or near-cancelled point: callers check the
/// result). `None` when a correction is not finite or some root does not get there. The
/// state-space loci and maps use it, each with its own `P′/P` in modal form (no polynomial).
pub fn aberth_by(
    guess: &[C64],
    max_sweeps: usize,
    tiny: f64,
    log_derivative: impl Fn(C64) -> Option<C64>,
) -> Option<Vec<C64>> {
    let m = guess.len();
    let mut z = guess.to_vec();
    let mut done = vec![false; m];
    let mut last = vec![f64::INFINITY; m];
    for _ in 0..max_sweeps {
        let mut all = true;
        for i in 0..m {
            if done[i] {
                continue;
            }
            let zi = z[i];
            let Some(d) = log_derivative(zi) else {
                done[i] = true;
                continue;
            };
            let mut rep = C64::new(0.0, 0.0);
            let mut sep2 = f64::INFINITY;
            for (j, zj) in z.iter().enumerate() {
                if j != i {
                    let dz = zi - zj;
                    let d2 = dz.norm_sqr();
                    rep += dz.conj() / d2;
                    sep2 = sep2.min(d2);
                }
            }
            let w = (d - rep).inv();
            if !(w.re.is_finite() && w.im.is_finite()) {
                return None;
            }
            z[i] = zi - w;
            let (h, size) = (w.norm(), zi.norm() + tiny);
            let cubic = h <= 1e-6 * size && h * h <= 1e-10 * sep2;
            if h <= 1e-13 * size || cubic || (h <= 1e-9 * size && h >= 0.5 * last[i]) {
                done[i] = true;
            } else {
                all = false;
            }
            last[i] = h;
        }
        if all {
            return Some(z);
        }
    }
    let ok = z
        .iter()
        .zip(&last)
        .zip(&done)
        .all(|((zi, h), d)| *d || *h <= 1e-7 * (zi.norm() + tiny));
    ok.then_some(z)
}

/// The Aberth–Ehrlich iteration of [`Poly::roots_from`] on ascending coefficients `coeffs`
/// (degree `guess.len()` ≥ 1, non-zero leading coefficient), started from `guess`; `None` when
/// it does not converge (relative correction below [`ABERTH_TOL`] within 60 sweeps) or leaves
/// a non-finite root. Imaginary parts below 1e-9 relative are zeroed.
pub fn aberth_from(coeffs: &[f64], guess: &[C64]) -> Option<Vec<C64>> {
    let n = guess.len();
    debug_assert_eq!(coeffs.len(), n + 1);
    let mut z: Vec<C64> = guess.to_vec();
    // Perturb exact duplicates so the Aberth correction is defined.
    // (Squared moduli throughout: `norm()` is a `hypot` call, the iteration's main cost.)
    let separate = |z: &mut [C64]| {
        for i in 1..n {
            let scale = 1.0 + z[i].norm_sqr().sqrt();
            for j in 0..i {
                if (z[i] - z[j]).norm_sqr() < 1e-24 * scale * scale {
                    z[i] += C64::new(1e-7, 1e-7) * scale;
                    break;
                }
            }
        }
    };
    separate(&mut z);
    // A guess made of real roots and exact conjugate pairs (what a locus sweep carries from
    // gain to gain) is iterated on one root per pair, keeping the structure; if that does not
    // converge within a few sweeps (a pair meeting the real axis at a breakaway), the general
    // iteration takes over from the same guess.
    if let Some(layout) = conjugate_layout(&z) {
        if aberth_sweeps(coeffs, &mut z, Some(&layout), 8) {
            return finish_roots(z);
        }
        z.copy_from_slice(guess);
        separate(&mut z);
    }
    if aberth_sweeps(coeffs, &mut z, None, 60) {
        finish_roots(z)
    } else {
        None
    }
}

/// Which roots of a guess are real (`partner[i] == i`) and which are exact conjugates
/// (`partner[i] = j` with `z_j = z̄ᵢ`); `None` when the guess is not structured so (or has
/// more than [`MAX_FAST_DEGREE`] roots).
struct ConjugateLayout {
    partner: [usize; MAX_FAST_DEGREE],
    /// The roots iterated on: the real ones and the member of each pair with Im > 0.
    rep: [bool; MAX_FAST_DEGREE],
}

/// Degrees up to which the Aberth iteration keeps per-root work arrays on the stack.
const MAX_FAST_DEGREE: usize = 16;

fn conjugate_layout(z: &[C64]) -> Option<ConjugateLayout> {
    let n = z.len();
    if n > MAX_FAST_DEGREE {
        return None;
    }
    let mut l = ConjugateLayout {
        partner: [usize::MAX; MAX_FAST_DEGREE],
        rep: [false; MAX_FAST_DEGREE],
    };
    for i in 0..n {
        if z[i].im == 0.0 {
            (l.partner[i], l.rep[i]) = (i, true);
        } else if z[i].im > 0.0 {
            let j = (0..n).find(|&j| l.partner[j] == usize::MAX && z[j] == z[i].conj())?;
            (l.partner[i], l.rep[i]) = (j, true);
            l.partner[j] = i;
        }
    }
    (0..n).all(|i| l.partner[i] != usize::MAX).then_some(l)
}

/// Gauss–Seidel Aberth sweeps on `z` (at most `max_sweeps`); true when converged. With a
/// `layout`, only its representatives are iterated (real roots with real corrections, the
/// conjugate partners mirrored); false as soon as a pair reaches the real axis.
fn aberth_sweeps(
    coeffs: &[f64],
    z: &mut [C64],
    layout: Option<&ConjugateLayout>,
    max_sweeps: usize,
) -> bool {
    let n = z.len();
    let tol2 = ABERTH_TOL * ABERTH_TOL;
    // Per root: |w|² of the last correction, Σ_j 1/|zᵢ − z_j|² and the scale 1 + |zᵢ|.
    let mut w2 = [0.0f64; MAX_FAST_DEGREE];
    let mut k2 = [0.0f64; MAX_FAST_DEGREE];
    let mut sc = [0.0f64; MAX_FAST_DEGREE];
    let small = n <= MAX_FAST_DEGREE;
    for _ in 0..max_sweeps {
        let mut done = true;
        for i in 0..n {
            if layout.is_some_and(|l| !l.rep[i]) {
                continue;
            }
            let zi = z[i];
            let (p, dp) = horner2(coeffs, zi);
            let (mut wn2, mut sum2) = (0.0, 0.0);
            if p.re != 0.0 || p.im != 0.0 {
                let mut sum = C64::new(0.0, 0.0);
                for (j, zj) in z.iter().enumerate() {
                    if j != i {
                        let inv = (zi - zj).inv();
                        sum += inv;
                        sum2 += inv.norm_sqr();
                    }
                }
                // w = (p/p′)/(1 − (p/p′)·Σ) = p/(p′ − p·Σ): one complex division.
                let mut w = p / (dp - p * sum);
                if !w.re.is_finite() || !w.im.is_finite() {
                    if layout.is_some() {
                        return false;
                    }
                    done = false;
                    if small {
                        (w2[i], sc[i]) = (f64::INFINITY, 1.0);
                    }
                    continue;
                }
                if let Some(l) = layout {
                    if l.partner[i] == i {
                        w.im = 0.0; // a real root of a real polynomial moves along the axis
                    }
                }
                z[i] = zi - w;
                wn2 = w.norm_sqr();
            }
            let scale = 1.0 + z[i].norm_sqr().sqrt();
            if wn2 >= tol2 * scale * scale {
                done = false;
            }
            if small {
                (w2[i], k2[i], sc[i]) = (wn2, sum2, scale);
            }
            if let Some(l) = layout {
                let j = l.partner[i];
                if j != i {
                    if z[i].im <= 0.0 {
                        return false;
                    }
                    z[j] = z[i].conj();
                    (w2[j], k2[j], sc[j]) = (w2[i], k2[i], sc[i]);
                }
            }
        }
        if !done && small {
            // Aberth converges cubically: after a correction wᵢ the error is about
            // |wᵢ|²·Σ_j |w_j|/|zᵢ − z_j|² (Aberth 1973; Bini 1996, §3). When that bound is ten
            // times below the tolerance for every root, the confirming sweep is skipped.
            let wmax = w2[..n].iter().fold(0.0f64, |a, &v| a.max(v)).sqrt();
            done = (0..n).all(|i| w2[i] * wmax * k2[i].max(0.0) <= 0.1 * ABERTH_TOL * sc[i]);
        }
        if done {
            return z.iter().all(|v| v.re.is_finite() && v.im.is_finite());
        }
    }
    false
}

/// Makes real/conjugate structure exact without reordering (imaginary parts below 1e-9
/// relative are zeroed).
fn finish_roots(mut z: Vec<C64>) -> Option<Vec<C64>> {
    for v in z.iter_mut() {
        if v.im.abs() <= 1e-9 * v.norm_sqr().sqrt().max(1e-300) {
            v.im = 0.0;
        }
    }
    Some(z)
}

/// Reorders `roots` so that `roots[i]` is the one closest to `guess[i]` (greedy matching on
/// sorted distances; extra roots go last). Used to keep root-locus branches continuous.
pub fn match_to(guess: &[C64], roots: Vec<C64>) -> Vec<C64> {
    if guess.is_empty() || guess.len() != roots.len() {
        return roots;
    }
    let n = roots.len();
    // Already matched (the usual case along a sweep): every root is strictly the closest one
    // to its own guess and to no other guess before it, which is what the greedy pass returns.
    let d2 = |i: usize, j: usize| (guess[i] - roots[j]).norm_sqr();
    let identity = (0..n).all(|i| {
        let own = d2(i, i);
        (0..n).all(|j| j == i || (own < d2(i, j) && own < d2(j, i)))
    });
    if identity {
        return roots;
    }
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            pairs.push((d2(i, j), i, j));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = vec![None; n];
    let mut taken = vec![false; n];
    for (_, i, j) in pairs {
        if out[i].is_none() && !taken[j] {
            out[i] = Some(roots[j]);
            taken[j] = true;
        }
    }
    out.into_iter()
        .enumerate()
        .map(|(i, v)| v.unwrap_or(roots[i]))
        .collect()
}

/// Damping ratio ζ and natural frequency ωn (rad/s) of a complex root (or real root, ζ = ±1).
pub fn damping(root: C64) -> (f64, f64) {
    let wn = root.norm();
    if wn == 0.0 {
        (1.0, 0.0)
    } else {
        (-root.re / wn, wn)
    }
}

/// A transfer function (or polynomial) in zero–pole–gain form:
/// `gain · Π(s − zᵢ) / Π(s − pⱼ)`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Zpk {
    /// High-frequency gain (leading-coefficient ratio).
    pub gain: f64,
    /// Zeros.
    pub zeros: Vec<C64>,
    /// Poles.
    pub poles: Vec<C64>,
}

impl Zpk {
    /// Numerator polynomial `gain · Π(s − zᵢ)`.
    pub fn numerator(&self) -> Poly {
        Poly::from_roots(self.gain, &self.zeros)
    }

    /// Denominator polynomial `Π(s − pⱼ)`.
    pub fn denominator(&self) -> Poly {
        Poly::from_roots(1.0, &self.poles)
    }

    /// Evaluates at a complex point.
    pub fn eval(&self, s: C64) -> C64 {
        let mut v = C64::new(self.gain, 0.0);
        for z in &self.zeros {
            v *= s - z;
        }
        for p in &self.poles {
            v /= s - p;
        }
        v
    }

    /// Removes zero–pole pairs closer than `tol·(1 + |p|)` (near cancellations).
    /// Returns the number of pairs removed.
    pub fn cancel(&mut self, tol: f64) -> usize {
        let mut removed = 0;
        let mut i = 0;
        while i < self.zeros.len() {
            let z = self.zeros[i];
            let hit = self
                .poles
                .iter()
                .position(|p| (p - z).norm() <= tol * (1.0 + p.norm()));
            if let Some(j) = hit {
                self.zeros.remove(i);
                self.poles.remove(j);
                removed += 1;
            } else {
                i += 1;
            }
        }
        removed
    }

    /// The numerator as a factored string, e.g. `-4.9717 (s + 0.3657)(s + 0.1107 ± j4.8943)`.
    pub fn numerator_string(&self, digits: usize) -> String {
        format!(
            "{} {}",
            fmt_num(self.gain, digits),
            factors_string(&self.zeros, digits)
        )
        .trim_end()
        .to_string()
    }
}

impl fmt::Display for Zpk {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let d = f.precision().unwrap_or(4);
        write!(
            f,
            "{} / {}",
            self.numerator_string(d),
            if self.poles.is_empty() {
                "1".to_string()
            } else {
                factors_string(&self.poles, d)
            }
        )
    }
}

/// Formats a number with `digits` significant digits (plain notation for moderate sizes).
pub fn fmt_num(v: f64, digits: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-4..6).contains(&mag) {
        return format!("{:.*e}", digits.saturating_sub(1), v);
    }
    let decimals = (digits as i32 - 1 - mag).max(0) as usize;
    format!("{v:.decimals$}")
}

/// Factors `(s + a)` and `(s + a ± jb)` for a conjugate-closed root set (roots with im < 0
/// are covered by their partner).
pub fn factors_string(roots: &[C64], digits: usize) -> String {
    let mut s = String::new();
    for r in roots {
        if r.im < 0.0 {
            continue;
        }
        let a = -r.re;
        let sign = if a < 0.0 { '-' } else { '+' };
        let a_s = fmt_num(a.abs(), digits);
        if r.im > 0.0 {
            s.push_str(&format!("(s {sign} {a_s} ± j{})", fmt_num(r.im, digits)));
        } else if a == 0.0 {
            s.push('s');
        } else {
            s.push_str(&format!("(s {sign} {a_s})"));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> C64 {
        C64::new(re, im)
    }

    #[test]
    fn roots_of_lightly_damped_cluster() {
        // (s+0.4435±j6.0212)(s+0.4734±j1.1819), the elastic transport's open-loop poles.
        let r0 = [
            c(-0.4734, 1.1819),
            c(-0.4734, -1.1819),
            c(-0.4435, 6.0212),
            c(-0.4435, -6.0212),
        ];
        let p = Poly::from_roots(1.0, &r0);
        let r = p.roots().unwrap();
        for (a, b) in r.iter().zip(r0.iter()) {
            assert!((a - b).norm() < 1e-12, "{a} vs {b}");
        }
    }

    #[test]
    fn roots_with_wide_spread_and_zero() {
        let r0 = [
            c(0.0, 0.0),
            c(-0.0575, 0.0),
            c(-397.75, 0.0),
            c(-21439.0, 0.0),
        ];
        let p = Poly::from_roots(2.5, &r0);
        let r = p.roots().unwrap();
        let mut want = r0.to_vec();
        sort_roots(&mut want);
        for (a, b) in r.iter().zip(want.iter()) {
            assert!((a - b).norm() <= 1e-10 * (1.0 + b.norm()), "{a} vs {b}");
        }
    }

    #[test]
    fn aberth_follows_guesses() {
        let r0 = [c(-1.0, 2.0), c(-1.0, -2.0), c(-3.0, 0.0)];
        let p = Poly::from_roots(1.0, &r0);
        let guess = [c(-3.1, 0.0), c(-0.9, 2.1), c(-0.9, -2.1)];
        let r = p.roots_from(&guess).unwrap();
        assert!((r[0] - r0[2]).norm() < 1e-12);
        assert!((r[1] - r0[0]).norm() < 1e-12);
        assert!((r[2] - r0[1]).norm() < 1e-12);
    }

    #[test]
    fn arithmetic_and_display() {
        let p = Poly::new(vec![1.0, 2.0]); // 1 + 2s
        let q = Poly::new(vec![-1.0, 0.0, 1.0]); // s² − 1
        assert_eq!(p.mul(&q).coeffs, vec![-1.0, -2.0, 1.0, 2.0]);
        assert_eq!(p.add(&q).coeffs, vec![0.0, 2.0, 1.0]);
        assert_eq!(q.reflect().coeffs, q.coeffs);
        assert_eq!(p.reflect().coeffs, vec![1.0, -2.0]);
        let z = Zpk {
            gain: -4.9717,
            zeros: vec![c(-0.3657, 0.0), c(-0.1107, 4.8943), c(-0.1107, -4.8943)],
            poles: vec![],
        };
        assert_eq!(
            z.numerator_string(4),
            "-4.972 (s + 0.3657)(s + 0.1107 ± j4.894)"
        );
    }

    #[test]
    fn cancel_removes_near_pairs() {
        let mut z = Zpk {
            gain: 1.0,
            zeros: vec![c(-1.0, 0.0), c(-5.0, 0.0)],
            poles: vec![c(-1.0 + 1e-9, 0.0), c(-2.0, 0.0)],
        };
        assert_eq!(z.cancel(1e-6), 1);
        assert_eq!(z.zeros, vec![c(-5.0, 0.0)]);
        assert_eq!(z.poles, vec![c(-2.0, 0.0)]);
    }
}
