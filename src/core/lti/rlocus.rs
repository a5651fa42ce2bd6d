//! Root loci: roots of `den(s) + k·num(s)` versus a scalar gain k (Evans 1950), and
//! parametric loci of closed-loop poles versus a design parameter (the LQR's ρ).
//!
//! The gain is stepped adaptively: a step is halved when some root moves more than
//! [`MAX_MOVE`] of its own scale (1 + |root|, so both the short-period and the aeroelastic
//! regions get smooth curves), and doubled when all move less than a quarter of that. Beyond
//! the far radius R ([`FAR_FACTOR`] times the largest open-loop pole or zero, past the region
//! the views fit) a move is measured by its chordal distance on the Riemann sphere of radius R
//! and may be [`FAR_MOVE`] of it, so a root running off to infinity (the locus polynomial
//! losing a degree at some gain k*) costs a few steps instead of a hundred per e-fold of
//! |root|; a state-space locus lands exactly on k* and marks that branch NaN (at infinity)
//! there, so no drawn segment jumps across the plane.
//! Roots at each step come from the Aberth–Ehrlich iteration warm-started at the previous
//! step's roots ([`Poly::roots_from`]), which keeps the branches continuous and ordered;
//! breakaway points are the roots of `den′·num − den·num′` with a real gain in range;
//! asymptotes have the centroid (Σp − Σz)/(n_p − n_z).
//!
//! **State-space loci** ([`root_locus_ss`], for models above [`POLY_LOCUS_MAX_N`] states):
//! no polynomial is formed. The locus is posed on the state space ([`SsLocus`]) as the roots
//! of `P_k(s) = φ(s)·f_k(s)`, `f_k(s) = (d_den + k·d_num) + c(sI − A)⁻¹(b_den + k·b_num)`,
//! `φ = det(sI − A)`: closed-loop poles `eig(A − k·b·c)` (b_den = 0, d_den = 1) or the zeros
//! of `(A, b_den + k·b_num, c)`. After one O(n³) eigen-decomposition `A = VΛV⁻¹`
//! ([`super::eigen::Eigen`]) `f_k(s) = d + Σⱼ rⱼ/(s − λⱼ)` with residues `rⱼ = (cV)ⱼ(V⁻¹b)ⱼ`,
//! so `P′/P = Σⱼ 1/(s − λⱼ) + f′/f` costs O(n) per root, and each gain step is an
//! Aberth–Ehrlich iteration (Aberth 1973; Bini, *Numer. Algorithms* 13, 1996) on `P_k`
//! warm-started from the previous gain (O(n²) per sweep, no O(n³) work per gain). Where the
//! iteration does not converge, or the modal form is not accurate, the roots come from one
//! O(n³) eigenvalue (or zeros) computation at that gain ([`SsLocus::direct_roots`]), matched
//! to the previous gain's. Breakaway points are located where two real branches turn complex
//! (or back) between gains and refined by bisection on `d k/dσ = 0` along the real axis.

use nalgebra::{DMatrix, DVector};

use super::linalg::{eig, CMatrix, C64};
use super::poly::{aberth_from, match_to, Poly};
use super::zeros::transmission_zeros;
use crate::core::error::{numerical, CoreResult};

/// Largest model order whose loci are computed from polynomials (the paper's 4-state model
/// and other small ones); above it [`root_locus_ss`] works on the state space.
pub const POLY_LOCUS_MAX_N: usize = 12;

/// Largest relative root displacement accepted in one gain step.
pub const MAX_MOVE: f64 = 0.01;

/// The far radius R of the step control is this multiple of the largest open-loop pole or zero
/// modulus (at least 1): beyond the views' fitted region (`FIT_REACH` = 3 times the same).
pub const FAR_FACTOR: f64 = 4.0;

/// Largest chordal displacement `R·|a − b| / √((R² + |a|²)(R² + |b|²))` (on the Riemann sphere
/// of radius R, at most 1) accepted in one gain step for a root beyond the far radius R: a
/// passage through infinity (half a great circle, π/2) takes about 16 steps.
pub const FAR_MOVE: f64 = 0.1;

/// The far radius R: [`FAR_FACTOR`] times the largest finite modulus in `roots` (at least 1).
pub fn far_radius<'a>(roots: impl IntoIterator<Item = &'a C64>) -> f64 {
    let r = roots
        .into_iter()
        .filter(|z| finite(z))
        .fold(1.0f64, |m, z| m.max(z.norm()));
    FAR_FACTOR * r
}

/// The step control's measure of a root's move from `a` to `b` (both finite), in units of
/// [`MAX_MOVE`]: the move relative to `1 + |root|` while both lie within the far radius, else
/// the smaller of that and the chordal distance scaled from [`FAR_MOVE`] to [`MAX_MOVE`].
fn root_move(a: C64, b: C64, far: f64) -> f64 {
    let (na, nb) = (a.norm(), b.norm());
    let d = (a - b).norm();
    let rel = d / (1.0 + na.min(nb));
    if na.max(nb) <= far {
        return rel;
    }
    let chord = far * d / ((far * far + na * na).sqrt() * (far * far + nb * nb).sqrt());
    rel.min(chord * (MAX_MOVE / FAR_MOVE))
}

/// Asymptotes of the branches that go to infinity.
#[derive(Clone, Debug, PartialEq)]
pub struct Asymptotes {
    /// Real-axis centroid (1/s).
    pub centroid: f64,
    /// Angles (rad) for the sign of the swept gain.
    pub angles_rad: Vec<f64>,
}

/// A breakaway (or break-in) point.
#[derive(Clone, Debug, PartialEq)]
pub struct Breakaway {
    /// The gain at which roots meet.
    pub gain: f64,
    /// The point in the s-plane.
    pub point: C64,
}

/// A root locus versus a scalar gain.
#[derive(Clone, Debug, PartialEq)]
pub struct RootLocus {
    /// The gain's name (e.g. `k22`).
    pub parameter: String,
    /// The gains, monotone from the start to the end of the range. The current gain is not
    /// one of them: the locus depends only on the range, so moving that gain inside it moves
    /// the markers ([`RootLocus::current_poles`]) and recomputes nothing else.
    pub gains: Vec<f64>,
    /// `branches[i][k]`: root i at `gains[k]` (NaN while it is at infinity).
    pub branches: Vec<Vec<C64>>,
    /// Roots of `den` (the locus starts there, ×).
    pub open_loop_poles: Vec<C64>,
    /// Roots of `num` (finite end points, ○).
    pub open_loop_zeros: Vec<C64>,
    /// Asymptotes (none when n_p ≤ n_z).
    pub asymptotes: Option<Asymptotes>,
    /// Breakaway points inside the gain range.
    pub breakaway: Vec<Breakaway>,
    /// The current gain.
    pub current_gain: f64,
    /// Closed-loop poles at the current gain.
    pub current_poles: Vec<C64>,
}

fn finite(z: &C64) -> bool {
    z.re.is_finite() && z.im.is_finite()
}

fn roots_padded(p: &Poly, n: usize, prev: Option<&[C64]>) -> CoreResult<Vec<C64>> {
    let prev_ok = prev.filter(|g| g.len() == p.degree() && g.iter().all(finite));
    let mut r = match prev_ok {
        Some(g) if p.degree() == n => p.roots_from(g)?,
        _ => p.roots()?,
    };
    while r.len() < n {
        r.push(C64::new(f64::NAN, f64::NAN));
    }
    r.truncate(n);
    if let Some(g) = prev {
        if prev_ok.is_none() || p.degree() != n {
            r = match_to(g, r);
        }
    }
    Ok(r)
}

/// The adaptive gain stepping shared by [`root_locus`] and [`root_locus_ss`]: from `k0` (roots
/// `first`) to `k1`, landing exactly on `at_infinity` (the gain where a root passes through
/// infinity) when it is inside the range; a step is halved while
/// some root moves more than [`MAX_MOVE`] by [`root_move`] (far radius `far`) and doubled (up
/// to span/40) when all move less than a quarter of that. `roots(k, columns, gains)` gives the
/// roots at `k`, branch-ordered like the last column.
fn trace_gains(
    gain_range: (f64, f64),
    far: f64,
    at_infinity: Option<f64>,
    first: Vec<C64>,
    mut roots: impl FnMut(f64, &[Vec<C64>], &[f64]) -> CoreResult<Vec<C64>>,
) -> CoreResult<(Vec<f64>, Vec<Vec<C64>>)> {
    let (k0, k1) = gain_range;
    let span = k1 - k0;
    let mut gains = vec![k0];
    let mut cols: Vec<Vec<C64>> = vec![first];
    let mut dk = span / 100.0;
    let dk_max = span / 40.0;
    let dk_min = span * 1e-7;
    let mut k = k0;
    let mut guard = 0;
    let inside = |g: f64| (g - k0) * (g - k1) < 0.0;
    // The gains to land on exactly, in sweep order.
    let stops: Vec<f64> = at_infinity.into_iter().filter(|g| inside(*g)).collect();
    let mut next_stop = 0;
    while (k1 - k) * span.signum() > 0.0 && guard < 5000 {
        guard += 1;
        let mut step = dk;
        if (k + step - k1) * span.signum() > 0.0 {
            step = k1 - k;
        }
        // The gain tried: k + step, or exactly the next stop when the step would pass it.
        let mut target = k + step;
        let mut landing = false;
        if let Some(&g) = stops.get(next_stop) {
            if (target - g) * span.signum() >= 0.0 {
                (step, target, landing) = (g - k, g, true);
            }
        }
        let cand = roots(target, &cols, &gains)?;
        let prev = cols.last().map(|c| c.as_slice()).unwrap_or_default();
        let mv = prev
            .iter()
            .zip(&cand)
            .filter(|(a, b)| finite(a) && finite(b))
            .map(|(a, b)| root_move(*a, *b, far))
            .fold(0.0f64, f64::max);
        if mv > MAX_MOVE && step.abs() > dk_min.abs() {
            dk = step * 0.5;
            continue;
        }
        k = target;
        if landing {
            next_stop += 1;
        }
        gains.push(k);
        cols.push(cand);
        if mv < MAX_MOVE / 4.0 {
            dk = (step * 2.0).clamp(-dk_max.abs(), dk_max.abs());
            if dk == 0.0 {
                dk = span / 100.0;
            }
        } else {
            dk = step;
        }
        if dk * span < 0.0 || dk == 0.0 {
            dk = span / 100.0;
        }
    }
    Ok((gains, cols))
}

/// The root locus of `den + k·num` for k from `gain_range.0` to `gain_range.1`,
/// with the closed-loop poles at `current_gain` (not added to the swept gains, so the locus
/// itself does not depend on it).
pub fn root_locus(
    parameter: &str,
    den: &Poly,
    num: &Poly,
    gain_range: (f64, f64),
    current_gain: f64,
) -> CoreResult<RootLocus> {
    let (k0, k1) = gain_range;
    if !(k0.is_finite() && k1.is_finite()) || k0 == k1 {
        return Err(numerical(
            "root locus",
            format!("invalid gain range {k0} … {k1} for {parameter}"),
        ));
    }
    if den.is_zero() {
        return Err(numerical("root locus", "the open-loop denominator is zero"));
    }
    let n = den.degree().max(num.degree());
    let mut first = roots_padded(&den.add_scaled(num, k0), n, None)?;
    crate::core::lti::linalg::sort_roots(&mut first);
    let zeros = if num.is_zero() {
        Vec::new()
    } else {
        num.roots()?
    };
    let far = far_radius(first.iter().chain(&zeros));
    let (gains, cols) = trace_gains(gain_range, far, None, first, |k, cols, _| {
        let prev = cols.last().cloned().unwrap_or_default();
        roots_padded(&den.add_scaled(num, k), n, Some(&prev))
    })?;
    complete_locus(parameter, den, num, gain_range, gains, &cols, current_gain)
}

/// The root locus of `den + k·num` at `points` evenly spaced gains from `gain_range.0` to
/// `gain_range.1` (python-control's `root_locus_map` on a fixed grid; roots by
/// [`roots_at_gains`]), with the closed-loop poles at `current_gain` (not added to the gains).
pub fn root_locus_uniform(
    parameter: &str,
    den: &Poly,
    num: &Poly,
    gain_range: (f64, f64),
    points: usize,
    current_gain: f64,
) -> CoreResult<RootLocus> {
    let (k0, k1) = gain_range;
    if !(k0.is_finite() && k1.is_finite()) || k0 == k1 || points < 2 {
        return Err(numerical(
            "root locus",
            format!("invalid gain grid {k0} … {k1} ({points} points) for {parameter}"),
        ));
    }
    let gains: Vec<f64> = (0..points)
        .map(|k| k0 + (k1 - k0) * (k as f64 / (points - 1) as f64))
        .collect();
    let cols = roots_at_gains(den, num, &gains)?;
    complete_locus(parameter, den, num, gain_range, gains, &cols, current_gain)
}

/// A root locus from its roots `cols[k]` at `gains[k]`: branches, open-loop poles and zeros,
/// asymptotes, breakaway points in `gain_range`, and the poles at `current_gain`.
fn complete_locus(
    parameter: &str,
    den: &Poly,
    num: &Poly,
    gain_range: (f64, f64),
    gains: Vec<f64>,
    cols: &[Vec<C64>],
    current_gain: f64,
) -> CoreResult<RootLocus> {
    let k1 = gain_range.1;
    let n = cols.first().map_or(0, Vec::len);
    let branches: Vec<Vec<C64>> = (0..n)
        .map(|i| cols.iter().map(|c| c[i]).collect())
        .collect();
    let open_loop_poles = den.roots()?;
    let open_loop_zeros = if num.is_zero() {
        Vec::new()
    } else {
        num.roots()?
    };
    let (np, nz) = (den.degree(), num.degree());
    let asymptotes = if np > nz && !num.is_zero() {
        let sp: f64 = open_loop_poles.iter().map(|p| p.re).sum();
        let sz: f64 = open_loop_zeros.iter().map(|z| z.re).sum();
        let q = (np - nz) as f64;
        // The branches at infinity satisfy s^q ≈ −k·(num_lead/den_lead).
        let sign = -(k1.signum()) * (num.leading() / den.leading()).signum();
        let base = if sign > 0.0 {
            0.0
        } else {
            std::f64::consts::PI
        };
        Some(Asymptotes {
            centroid: (sp - sz) / q,
            angles_rad: (0..(np - nz))
                .map(|l| (base + 2.0 * std::f64::consts::PI * l as f64) / q)
                .collect(),
        })
    } else {
        None
    };
    let breakaway = breakaway_points(den, num, gain_range)?;
    let current_poles = den.add_scaled(num, current_gain).roots()?;
    Ok(RootLocus {
        parameter: parameter.to_string(),
        gains,
        branches,
        open_loop_poles,
        open_loop_zeros,
        asymptotes,
        breakaway,
        current_gain,
        current_poles,
    })
}

/// Roots of `den + k·num` at each of the given `gains` (a fixed-gain root locus, as
/// python-control's `root_locus_map`): the first by the companion method, each next one by the
/// Aberth–Ehrlich iteration warm-started at the previous gain's roots, so that `out[k][i]` is
/// branch i at `gains[k]` (NaN while a root is at infinity).
pub fn roots_at_gains(den: &Poly, num: &Poly, gains: &[f64]) -> CoreResult<Vec<Vec<C64>>> {
    if den.is_zero() {
        return Err(numerical("root locus", "the open-loop denominator is zero"));
    }
    let n = den.degree().max(num.degree());
    let mut out: Vec<Vec<C64>> = Vec::with_capacity(gains.len());
    let mut guess: Vec<C64> = Vec::with_capacity(n);
    // den + k·num, formed in place per gain (the same sums as `Poly::add_scaled`).
    let mut buf: Vec<f64> = Vec::with_capacity(n + 1);
    for (idx, &k) in gains.iter().enumerate() {
        buf.clear();
        buf.extend((0..=n).map(|i| {
            let d = den.coeffs.get(i).copied().unwrap_or(0.0);
            match num.coeffs.get(i) {
                Some(v) => d + k * v,
                None => d,
            }
        }));
        while buf.last() == Some(&0.0) {
            buf.pop();
        }
        let full_degree = buf.len() == n + 1;
        // Predictor: quadratic (Lagrange) extrapolation of each branch from the three previous
        // gains (linear from two), so one Aberth sweep usually meets the tolerance.
        let r = if idx >= 2 && full_degree && n > 0 {
            let (prev, before) = (&out[idx - 1], &out[idx - 2]);
            let (k0, k1) = (gains[idx - 2], gains[idx - 1]);
            guess.clear();
            let kq = if idx >= 3 { gains[idx - 3] } else { f64::NAN };
            let distinct = idx >= 3 && kq != k0 && kq != k1 && k0 != k1;
            if distinct && out[idx - 3].len() == n {
                let oldest = &out[idx - 3];
                let l_q = (k - k0) * (k - k1) / ((kq - k0) * (kq - k1));
                let l_0 = (k - kq) * (k - k1) / ((k0 - kq) * (k0 - k1));
                let l_1 = (k - kq) * (k - k0) / ((k1 - kq) * (k1 - k0));
                guess.extend(
                    prev.iter()
                        .zip(before)
                        .zip(oldest)
                        .map(|((a, b), c)| a * l_1 + b * l_0 + c * l_q),
                );
            } else {
                let t = if k1 != k0 { (k - k1) / (k1 - k0) } else { 0.0 };
                guess.extend(prev.iter().zip(before).map(|(a, b)| a + (a - b) * t));
            }
            if guess.iter().all(finite) {
                match aberth_from(&buf, &guess) {
                    Some(z) => z,
                    None => match_to(&guess, Poly::new(buf.clone()).roots()?),
                }
            } else {
                roots_padded(&Poly::new(buf.clone()), n, Some(prev))?
            }
        } else {
            let p = Poly::new(buf.clone());
            match (idx, out.last()) {
                (0, _) | (_, None) => roots_padded(&p, n, None)?,
                (_, Some(prev)) => roots_padded(&p, n, Some(prev))?,
            }
        };
        out.push(r);
    }
    Ok(out)
}

/// Breakaway points: roots of `den′·num − den·num′` where `k = −den/num` is real and inside
/// the gain range.
pub fn breakaway_points(
    den: &Poly,
    num: &Poly,
    gain_range: (f64, f64),
) -> CoreResult<Vec<Breakaway>> {
    if num.is_zero() {
        return Ok(Vec::new());
    }
    let q = den.derivative().mul(num).sub(&den.mul(&num.derivative()));
    let q = q.trim_relative(1e-13);
    if q.degree() == 0 {
        return Ok(Vec::new());
    }
    let (lo, hi) = (
        gain_range.0.min(gain_range.1),
        gain_range.0.max(gain_range.1),
    );
    let mut out = Vec::new();
    for s in q.roots()? {
        let nv = num.eval(s);
        if nv.norm() == 0.0 {
            continue;
        }
        let k = -den.eval(s) / nv;
        if k.im.abs() <= 1e-8 * (1.0 + k.re.abs()) && k.re >= lo && k.re <= hi && s.im >= 0.0 {
            out.push(Breakaway {
                gain: k.re,
                point: s,
            });
        }
    }
    Ok(out)
}

/// A root locus posed on the state space: the roots of
/// `φ(s)·[(d_den + k·d_num) + c(sI − A)⁻¹(b_den + k·b_num)]`, `φ(s) = det(sI − A)`.
///
/// With `den = φ·(d_den + c(sI − A)⁻¹b_den)` and `num = φ·(d_num + c(sI − A)⁻¹b_num)` these
/// are the roots of `den + k·num` of [`root_locus`], without forming either polynomial.
#[derive(Clone, Debug, PartialEq)]
pub struct SsLocus {
    a: DMatrix<f64>,
    b_den: DVector<f64>,
    b_num: DVector<f64>,
    c: DVector<f64>,
    d_den: f64,
    d_num: f64,
}

impl SsLocus {
    /// The locus of `φ·[(d_den + k·d_num) + c(sI − A)⁻¹(b_den + k·b_num)]`.
    pub fn new(
        a: &DMatrix<f64>,
        b_den: &DVector<f64>,
        b_num: &DVector<f64>,
        c: &DVector<f64>,
        d_den: f64,
        d_num: f64,
    ) -> Self {
        SsLocus {
            a: a.clone(),
            b_den: b_den.clone(),
            b_num: b_num.clone(),
            c: c.clone(),
            d_den,
            d_num,
        }
    }

    /// Closed-loop poles of `ẋ = Ax + bu, y = cx + du` under `u = −k·y`: the roots of
    /// `det(sI − A)·(1 + k·(d + c(sI − A)⁻¹b))`.
    pub fn closed_loop(a: &DMatrix<f64>, b: &DVector<f64>, c: &DVector<f64>, d: f64) -> Self {
        SsLocus {
            a: a.clone(),
            b_den: DVector::zeros(a.nrows()),
            b_num: b.clone(),
            c: c.clone(),
            d_den: 1.0,
            d_num: d,
        }
    }

    /// Transmission zeros of `(A, b_den + k·b_num, c, 0)` versus k.
    pub fn zeros(
        a: &DMatrix<f64>,
        b_den: &DVector<f64>,
        b_num: &DVector<f64>,
        c: &DVector<f64>,
    ) -> Self {
        SsLocus {
            a: a.clone(),
            b_den: b_den.clone(),
            b_num: b_num.clone(),
            c: c.clone(),
            d_den: 0.0,
            d_num: 0.0,
        }
    }

    /// Order n of A.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }

    /// The roots at gain k by one O(n³) computation: `eig(A − b·c/d)` with
    /// `b = b_den + k·b_num`, `d = d_den + k·d_num` when d ≠ 0, else the transmission zeros
    /// of `(A, b, c, 0)` (staircase + QZ, [`super::zeros`]).
    pub fn direct_roots(&self, k: f64) -> CoreResult<Vec<C64>> {
        self.roots_of(
            &(&self.b_den + &self.b_num * k),
            self.d_den + k * self.d_num,
        )
    }

    /// Roots of `den` (k = 0).
    pub fn den_roots(&self) -> CoreResult<Vec<C64>> {
        self.roots_of(&self.b_den, self.d_den)
    }

    /// Roots of `num` (the finite end points, k → ∞).
    pub fn num_roots(&self) -> CoreResult<Vec<C64>> {
        self.roots_of(&self.b_num, self.d_num)
    }

    /// The gain k* ≠ 0 at which the locus polynomial loses a degree (its leading coefficient,
    /// `d_den + k·d_num` or else the first Markov parameter `c·Aⁱ·(b_den + k·b_num)` that is
    /// not zero for both, vanishes) and a root passes through infinity; `None` when den and
    /// num differ in degree (or neither leading coefficient is found within `c·A·b`).
    pub fn degree_drop_gain(&self) -> Option<f64> {
        let scale = self.b_den.amax().max(self.b_num.amax()) * self.c.amax();
        let drop = |den: f64, num: f64, tol: f64| -> Option<Option<f64>> {
            let (zd, zn) = (den.abs() <= tol, num.abs() <= tol);
            match (zd, zn) {
                (true, true) => None,
                (false, false) => Some(Some(-den / num)),
                _ => Some(None),
            }
        };
        if let Some(k) = drop(self.d_den, self.d_num, 1e-13 * scale) {
            return k;
        }
        let mut b = (self.b_den.clone(), self.b_num.clone());
        let mut tol = 1e-13 * scale;
        for _ in 0..2 {
            if let Some(k) = drop(self.c.dot(&b.0), self.c.dot(&b.1), tol) {
                return k;
            }
            b = (&self.a * &b.0, &self.a * &b.1);
            tol *= self.a.amax() * self.n_states() as f64;
        }
        None
    }

    fn roots_of(&self, b: &DVector<f64>, d: f64) -> CoreResult<Vec<C64>> {
        let n = self.n_states();
        let scale = b.amax() * self.c.amax();
        if d != 0.0 && d.abs() > 1e-13 * scale {
            return eig(&(&self.a - b * self.c.transpose() / d));
        }
        if b.amax() == 0.0 || self.c.amax() == 0.0 {
            return Ok(Vec::new()); // identically zero
        }
        transmission_zeros(
            &self.a,
            &DMatrix::from_column_slice(n, 1, b.as_slice()),
            &DMatrix::from_row_slice(1, n, self.c.as_slice()),
            &DMatrix::zeros(1, 1),
        )
    }
}

/// The modal form of an [`SsLocus`]: `f_k(s) = d_den + k·d_num + Σⱼ (rd_j + k·rn_j)/(s − λⱼ)`.
#[derive(Clone, Debug)]
struct ModalLocus {
    lambda: Vec<C64>,
    rd: Vec<C64>,
    rn: Vec<C64>,
    d_den: f64,
    d_num: f64,
    /// max |λ| (≥ 1e-300), the scale of the convergence test.
    scale: f64,
}

/// Largest accepted `‖V‖_F·‖V⁻¹‖_F / n` of the eigenvector basis of a modal locus.
const LOCUS_MAX_COND: f64 = 1e6;

/// Accepted relative disagreement of the modal `f_k` with the Hessenberg evaluation
/// ([`super::statespace::FreqEvaluator`]) at the check points.
const LOCUS_MODAL_TOL: f64 = 1e-8;

/// Aberth sweeps per gain before the direct O(n³) roots are used instead.
const ABERTH_MAX_SWEEPS: usize = 60;

impl ModalLocus {
    fn new(sys: &SsLocus) -> Option<Self> {
        let n = sys.n_states();
        if n == 0 {
            return None;
        }
        let e = super::eigen::Eigen::new(&sys.a).ok()?;
        let vinv = e.inverse_vectors().ok()?;
        let v = e.vectors();
        let cond = v.norm() * vinv.norm() / n as f64;
        if !(cond.is_finite() && cond <= LOCUS_MAX_COND) {
            return None;
        }
        let cv = super::linalg::real_times_complex(
            &DMatrix::from_column_slice(1, n, sys.c.as_slice()),
            v,
        );
        let res = |b: &DVector<f64>| -> Vec<C64> {
            let vb =
                &vinv * super::linalg::to_complex(&DMatrix::from_column_slice(n, 1, b.as_slice()));
            (0..n).map(|j| cv[j] * vb[j]).collect()
        };
        let lambda = e.values().to_vec();
        let scale = lambda.iter().fold(1e-300f64, |m, l| m.max(l.norm()));
        let ml = ModalLocus {
            rd: res(&sys.b_den),
            rn: res(&sys.b_num),
            lambda,
            d_den: sys.d_den,
            d_num: sys.d_num,
            scale,
        };
        ml.agrees(sys).then_some(ml)
    }

    /// `(g_den(s), g_num(s))` in modal form.
    fn eval(&self, s: C64) -> (C64, C64) {
        let mut gd = C64::new(self.d_den, 0.0);
        let mut gn = C64::new(self.d_num, 0.0);
        for ((l, rd), rn) in self.lambda.iter().zip(&self.rd).zip(&self.rn) {
            let t = (s - l).inv();
            gd += rd * t;
            gn += rn * t;
        }
        (gd, gn)
    }

    /// Whether the modal form reproduces the Hessenberg evaluation of both transfer functions
    /// at points spread over the modes' range.
    fn agrees(&self, sys: &SsLocus) -> bool {
        let n = sys.n_states();
        let b = DMatrix::from_fn(
            n,
            2,
            |i, j| if j == 0 { sys.b_den[i] } else { sys.b_num[i] },
        );
        let ss = match super::statespace::StateSpace::new(
            sys.a.clone(),
            b,
            DMatrix::from_row_slice(1, n, sys.c.as_slice()),
            Some(DMatrix::from_row_slice(1, 2, &[sys.d_den, sys.d_num])),
        ) {
            Ok(ss) => ss,
            Err(_) => return false,
        };
        let ev = super::statespace::FreqEvaluator::new(&ss);
        let lo = self
            .lambda
            .iter()
            .map(|l| l.norm())
            .filter(|w| *w > 0.0)
            .fold(f64::INFINITY, f64::min);
        let lo = if lo.is_finite() { lo } else { 1.0 };
        let mut pts = Vec::new();
        let mut w = lo * 0.1;
        while w < self.scale * 10.0 {
            pts.push(C64::new(-0.05 * w, w));
            pts.push(C64::new(0.3 * w, 0.7 * w));
            w *= 4.0;
        }
        for s in pts {
            let Ok(g) = ev.eval(s) else { continue };
            let (gd, gn) = self.eval(s);
            let scale = g[(0, 0)].norm().max(g[(0, 1)].norm());
            let err = (gd - g[(0, 0)]).norm().max((gn - g[(0, 1)]).norm());
            if err.is_nan() || err > LOCUS_MODAL_TOL * scale {
                return false;
            }
        }
        true
    }

    /// The roots of `P_k` by the Aberth–Ehrlich iteration from `guess`; `None` when some root
    /// does not converge within [`ABERTH_MAX_SWEEPS`] sweeps.
    fn aberth(&self, k: f64, guess: &[C64]) -> Option<Vec<C64>> {
        let r: Vec<C64> = self
            .rd
            .iter()
            .zip(&self.rn)
            .map(|(a, b)| a + b * k)
            .collect();
        let d = C64::new(self.d_den + k * self.d_num, 0.0);
        if guess.iter().any(|v| !finite(v)) {
            return None;
        }
        let tiny = 1e-8 * self.scale;
        super::poly::aberth_by(guess, ABERTH_MAX_SWEEPS, tiny, |zi| {
            let mut sphi = C64::new(0.0, 0.0);
            let mut f = d;
            let mut fp = C64::new(0.0, 0.0);
            for (l, rj) in self.lambda.iter().zip(&r) {
                let mut dz = zi - l;
                if dz.re == 0.0 && dz.im == 0.0 {
                    // An iterate exactly on an open-loop pole: evaluate a rounding step away.
                    dz = C64::new(1e-14 * (1.0 + l.norm()), 0.0);
                }
                let t = dz.inv();
                sphi += t;
                let rt = rj * t;
                f += rt;
                fp -= rt * t;
            }
            (f.re != 0.0 || f.im != 0.0).then(|| sphi + fp / f)
        })
    }

    /// `h(σ) = g_den′·g_num − g_den·g_num′` on the real axis (zero where dk/dσ = 0).
    fn breakaway_fn(&self, sigma: f64) -> f64 {
        let s = C64::new(sigma, 0.0);
        let (mut gd, mut gn) = (C64::new(self.d_den, 0.0), C64::new(self.d_num, 0.0));
        let (mut gdp, mut gnp) = (C64::new(0.0, 0.0), C64::new(0.0, 0.0));
        for ((l, rd), rn) in self.lambda.iter().zip(&self.rd).zip(&self.rn) {
            let t = (s - l).inv();
            gd += rd * t;
            gn += rn * t;
            gdp -= rd * t * t;
            gnp -= rn * t * t;
        }
        (gdp * gn - gd * gnp).re
    }

    /// `k(σ) = −g_den(σ)/g_num(σ)`.
    fn gain_at(&self, sigma: f64) -> f64 {
        let (gd, gn) = self.eval(C64::new(sigma, 0.0));
        (-gd / gn).re
    }
}

fn is_real(z: &C64) -> bool {
    z.im.abs() <= 1e-9 * (1.0 + z.norm())
}

/// Breakaway (break-in) points of traced branches: where a pair of real roots becomes a
/// complex pair (or back) between two gains, refined by bisection of `dk/dσ = 0` between the
/// two real roots.
fn breakaway_from_branches(
    modal: Option<&ModalLocus>,
    gains: &[f64],
    cols: &[Vec<C64>],
    gain_range: (f64, f64),
) -> Vec<Breakaway> {
    let (lo, hi) = (
        gain_range.0.min(gain_range.1),
        gain_range.0.max(gain_range.1),
    );
    let mut out = Vec::new();
    for w in 1..cols.len() {
        let (a, b) = (&cols[w - 1], &cols[w]);
        for i in 0..a.len() {
            // i turns complex (Im > 0) between the gains; its partner is the conjugate.
            let (real_side, cplx_side, kk) = if is_real(&a[i]) && !is_real(&b[i]) && b[i].im > 0.0 {
                (a, b, (gains[w - 1], gains[w]))
            } else if !is_real(&a[i]) && a[i].im > 0.0 && is_real(&b[i]) {
                (b, a, (gains[w], gains[w - 1]))
            } else {
                continue;
            };
            let partner = (0..a.len()).filter(|&j| j != i).min_by(|&x, &y| {
                (cplx_side[x] - cplx_side[i].conj())
                    .norm()
                    .total_cmp(&(cplx_side[y] - cplx_side[i].conj()).norm())
            });
            let Some(j) = partner else { continue };
            if !is_real(&real_side[j]) || !finite(&real_side[j]) || !finite(&real_side[i]) {
                continue;
            }
            let (mut x0, mut x1) = (real_side[i].re, real_side[j].re);
            let (mut point, mut gain) = (0.5 * (x0 + x1), 0.5 * (kk.0 + kk.1));
            if let Some(m) = modal {
                let (mut h0, h1) = (m.breakaway_fn(x0), m.breakaway_fn(x1));
                if h0.is_finite() && h1.is_finite() && h0 * h1 < 0.0 {
                    for _ in 0..80 {
                        let xm = 0.5 * (x0 + x1);
                        let hm = m.breakaway_fn(xm);
                        if hm * h0 <= 0.0 {
                            x1 = xm;
                        } else {
                            x0 = xm;
                            h0 = hm;
                        }
                    }
                    point = 0.5 * (x0 + x1);
                    let g = m.gain_at(point);
                    if g.is_finite() {
                        gain = g;
                    }
                }
            }
            if gain >= lo && gain <= hi {
                out.push(Breakaway {
                    gain,
                    point: C64::new(point, 0.0),
                });
            }
        }
    }
    out
}

/// The Aberth starting guess at gain `k`: each branch extrapolated linearly from the last two
/// gains, in `1/s` for a root beyond the far radius `far` (a root growing like `1/(k − k*)`
/// near a passage through infinity is nearly linear there; a NaN, at infinity, is `1/s = 0`).
fn predict(cols: &[Vec<C64>], gains: &[f64], k: f64, far: f64) -> Vec<C64> {
    let (c, g) = (cols.len(), gains.len());
    let prev = cols.last().map(|c| c.as_slice()).unwrap_or_default();
    if c < 2 || g < 2 || gains[g - 1] == gains[g - 2] {
        return prev.to_vec();
    }
    let t = (k - gains[g - 1]) / (gains[g - 1] - gains[g - 2]);
    let inv = |z: &C64| {
        if finite(z) {
            z.inv()
        } else {
            C64::new(0.0, 0.0)
        }
    };
    prev.iter()
        .zip(&cols[c - 2])
        .map(|(a, b)| {
            let far_a = !finite(a) || a.norm() > far;
            if far_a && finite(b) && b.norm() > far {
                let w = inv(a) + (inv(a) - inv(b)) * t;
                let z = w.inv();
                if finite(&z) {
                    return z;
                }
            }
            if finite(a) && finite(b) {
                a + (a - b) * t
            } else {
                *a
            }
        })
        .collect()
}

/// Pads `r` with NaN (roots at infinity) or truncates it to `n` and matches it to `prev`.
fn pad_match(mut r: Vec<C64>, n: usize, prev: Option<&[C64]>) -> Vec<C64> {
    while r.len() < n {
        r.push(C64::new(f64::NAN, f64::NAN));
    }
    r.truncate(n);
    match prev {
        Some(p) => match_to(p, r),
        None => r,
    }
}

/// The root locus of an [`SsLocus`] for k from `gain_range.0` to `gain_range.1` (the same
/// stepping, fields and conventions as [`root_locus`]; see the module docs for the method).
pub fn root_locus_ss(
    parameter: &str,
    sys: &SsLocus,
    gain_range: (f64, f64),
    current_gain: f64,
) -> CoreResult<RootLocus> {
    let (k0, k1) = gain_range;
    if !(k0.is_finite() && k1.is_finite()) || k0 == k1 {
        return Err(numerical(
            "root locus",
            format!("invalid gain range {k0} … {k1} for {parameter}"),
        ));
    }
    let open_loop_poles = sys.den_roots()?;
    let open_loop_zeros = sys.num_roots()?;
    let (np, nz) = (open_loop_poles.len(), open_loop_zeros.len());
    let n = np.max(nz);
    let modal = ModalLocus::new(sys);
    let at_k0 = sys.direct_roots(k0)?;
    let mut first = pad_match(at_k0.clone(), n, None);
    crate::core::lti::linalg::sort_roots(&mut first);
    let far = far_radius(open_loop_poles.iter().chain(&open_loop_zeros).chain(&first));
    let k_inf = if np == nz {
        sys.degree_drop_gain()
    } else {
        None
    };
    let (gains, cols) = trace_gains(gain_range, far, k_inf, first, |k, cols, gains| {
        let prev = cols.last().map(|c| c.as_slice()).unwrap_or_default();
        if let Some(m) = &modal {
            let guess = predict(cols, gains, k, far);
            if Some(k) == k_inf {
                // One root is at infinity: the finite ones, that one NaN.
                let Some(gone) = (0..guess.len()).max_by(|&i, &j| {
                    let size = |z: &C64| if finite(z) { z.norm() } else { f64::INFINITY };
                    size(&guess[i]).total_cmp(&size(&guess[j]))
                }) else {
                    return Ok(Vec::new());
                };
                let others = |v: &[C64]| -> Vec<C64> {
                    v.iter()
                        .enumerate()
                        .filter(|(i, _)| *i != gone)
                        .map(|(_, z)| *z)
                        .collect()
                };
                if let Some(r) = m.aberth(k, &others(&guess)) {
                    let mut r = match_to(&others(prev), r);
                    r.insert(gone, C64::new(f64::NAN, f64::NAN));
                    return Ok(r);
                }
            } else if let Some(r) = m.aberth(k, &guess) {
                return Ok(match_to(prev, r));
            }
        }
        Ok(pad_match(sys.direct_roots(k)?, n, Some(prev)))
    })?;
    let branches: Vec<Vec<C64>> = (0..n)
        .map(|i| cols.iter().map(|c| c[i]).collect())
        .collect();
    let asymptotes = if np > nz {
        let sp: f64 = open_loop_poles.iter().map(|p| p.re).sum();
        let sz: f64 = open_loop_zeros.iter().map(|z| z.re).sum();
        let q = (np - nz) as f64;
        // sign(num/den) at a real s beyond every root = sign of the leading-coefficient ratio.
        let r = open_loop_poles
            .iter()
            .chain(&open_loop_zeros)
            .fold(1.0f64, |m, z| m.max(z.norm()));
        let s_far = C64::new(1e3 * r, 0.0);
        let ratio = match &modal {
            Some(m) => {
                let (gd, gn) = m.eval(s_far);
                (gn / gd).re
            }
            None => {
                let (gd, gn) = ss_eval(sys, s_far)?;
                (gn / gd).re
            }
        };
        let sign = -(k1.signum()) * ratio.signum();
        let base = if sign > 0.0 {
            0.0
        } else {
            std::f64::consts::PI
        };
        Some(Asymptotes {
            centroid: (sp - sz) / q,
            angles_rad: (0..(np - nz))
                .map(|l| (base + 2.0 * std::f64::consts::PI * l as f64) / q)
                .collect(),
        })
    } else {
        None
    };
    let breakaway = breakaway_from_branches(modal.as_ref(), &gains, &cols, gain_range);
    // The markers at the start of the range are its first roots (one O(n³) solve, not two:
    // a locus traced without its own gain is asked for exactly that).
    let current_poles = if current_gain == k0 {
        at_k0
    } else {
        sys.direct_roots(current_gain)?
    };
    Ok(RootLocus {
        parameter: parameter.to_string(),
        gains,
        branches,
        open_loop_poles,
        open_loop_zeros,
        asymptotes,
        breakaway,
        current_gain,
        current_poles,
    })
}

/// `(g_den(s), g_num(s))` by the Hessenberg evaluation.
fn ss_eval(sys: &SsLocus, s: C64) -> CoreResult<(C64, C64)> {
    let n = sys.n_states();
    let b = DMatrix::from_fn(
        n,
        2,
        |i, j| if j == 0 { sys.b_den[i] } else { sys.b_num[i] },
    );
    let ss = super::statespace::StateSpace::new(
        sys.a.clone(),
        b,
        DMatrix::from_row_slice(1, n, sys.c.as_slice()),
        Some(DMatrix::from_row_slice(1, 2, &[sys.d_den, sys.d_num])),
    )?;
    let g: CMatrix = ss.eval(s)?;
    Ok((g[(0, 0)], g[(0, 1)]))
}

/// A locus of closed-loop poles versus a design parameter (e.g. ρ of the LQR).
#[derive(Clone, Debug, PartialEq)]
pub struct ParametricLocus {
    /// The parameter's name.
    pub parameter: String,
    /// Parameter values, in sweep order.
    pub values: Vec<f64>,
    /// `branches[i][k]`: pole i at `values[k]`, matched for continuity.
    pub branches: Vec<Vec<C64>>,
    /// The current value.
    pub current_value: f64,
    /// Poles at the current value.
    pub current_poles: Vec<C64>,
}

impl ParametricLocus {
    /// Assembles a locus from the poles at each value (matched to the previous value's).
    pub fn from_columns(
        parameter: &str,
        values: Vec<f64>,
        columns: Vec<Vec<C64>>,
        current_value: f64,
        current_poles: Vec<C64>,
    ) -> Self {
        let n = columns.first().map(|c| c.len()).unwrap_or(0);
        let mut matched: Vec<Vec<C64>> = Vec::with_capacity(columns.len());
        for c in columns {
            let c = match matched.last() {
                Some(prev) => match_to(prev, c),
                None => c,
            };
            matched.push(c);
        }
        let branches = (0..n)
            .map(|i| {
                matched
                    .iter()
                    .map(|c| c.get(i).copied().unwrap_or(C64::new(f64::NAN, f64::NAN)))
                    .collect()
            })
            .collect();
        ParametricLocus {
            parameter: parameter.to_string(),
            values,
            branches,
            current_value,
            current_poles,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_order_locus_and_breakaway() {
        // 1 + k/(s(s+2)): breakaway at s = −1, k = 1; asymptotes at −1, ±90°.
        let den = Poly::new(vec![0.0, 2.0, 1.0]);
        let num = Poly::constant(1.0);
        let rl = root_locus("k", &den, &num, (0.0, 5.0), 2.0).unwrap();
        assert_eq!(rl.breakaway.len(), 1);
        assert!((rl.breakaway[0].point - C64::new(-1.0, 0.0)).norm() < 1e-9);
        assert!((rl.breakaway[0].gain - 1.0).abs() < 1e-9);
        let asy = rl.asymptotes.unwrap();
        assert!((asy.centroid + 1.0).abs() < 1e-12);
        assert!((asy.angles_rad[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // The current gain marks the poles there; it is not a swept gain (the locus does not
        // depend on it), and the locus is the same for another current gain.
        assert!(!rl.gains.contains(&2.0));
        let other = root_locus("k", &den, &num, (0.0, 5.0), 3.0).unwrap();
        assert_eq!((&other.gains, &other.branches), (&rl.gains, &rl.branches));
        for r in &rl.current_poles {
            assert!((r.re + 1.0).abs() < 1e-9 && (r.im.abs() - 1.0).abs() < 1e-9);
        }
        // branches are continuous: consecutive points are close
        for b in &rl.branches {
            for w in b.windows(2) {
                assert!((w[1] - w[0]).norm() < 0.2, "{w:?}");
            }
        }
    }

    /// `φ(s)·(d + c(sI − A)⁻¹b)` for a diagonal `A = diag(λ)`, as a polynomial (independent
    /// of the state-space locus): `d·Π(s − λⱼ) + Σᵢ cᵢbᵢ·Π_{j≠i}(s − λⱼ)`.
    fn diag_numerator(lambda: &[f64], b: &[f64], c: &[f64], d: f64) -> Poly {
        let root = |l: f64| C64::new(l, 0.0);
        let all: Vec<C64> = lambda.iter().map(|l| root(*l)).collect();
        let mut p = Poly::from_roots(d, &all);
        for i in 0..lambda.len() {
            let others: Vec<C64> = (0..lambda.len())
                .filter(|j| *j != i)
                .map(|j| all[j])
                .collect();
            p = p.add_scaled(&Poly::from_roots(1.0, &others), c[i] * b[i]);
        }
        p
    }

    #[test]
    fn a_root_through_infinity_costs_few_gains_and_is_nan_there() {
        // A = diag(λ); the leading coefficient of the locus polynomial vanishes at k* = 1:
        // zeros of (A, b_den + k·b_num, c) with c·b_den = 1, c·b_num = −1, and closed-loop
        // poles of (A, b, c, d = −1) (1 + k·d = 0). A root runs off to infinity as k → k*
        // (like 1/(k − k*)) and comes back from the other side. Before the far-radius step
        // control this took ≈ 100 gains per e-fold of |root| beyond R (4 150 gains, 2 596 of
        // them beyond R, in the first case; now 1 558 and 40).
        let lambda = [-1.0, -2.0, -3.0, -5.0, -8.0];
        let c = [1.0, 1.0, 1.0, 1.0, 1.0];
        let b_den = [0.3, 0.2, 0.1, 0.25, 0.15];
        let b_num = [-0.1, -0.4, -0.2, -0.1, -0.2];
        let a = DMatrix::from_diagonal(&DVector::from_column_slice(&lambda));
        let v = DVector::from_column_slice;
        let zeros = SsLocus::zeros(&a, &v(&b_den), &v(&b_num), &v(&c));
        let poles = SsLocus::closed_loop(&a, &v(&b_num), &v(&c), -1.0);
        let cases = [
            (zeros, [0.0; 5], [0.0, 0.0], 4),
            (poles, [0.0; 5], [1.0, -1.0], 5),
        ];
        for (sys, b0, d, n) in cases {
            assert_eq!(sys.degree_drop_gain(), Some(1.0));
            let rl = root_locus_ss("k", &sys, (0.0, 2.0), 0.5).unwrap();
            let far = far_radius(rl.open_loop_poles.iter().chain(&rl.open_loop_zeros));
            // The passage beyond the far radius takes a few dozen gains.
            let beyond = (0..rl.gains.len())
                .filter(|&i| rl.branches.iter().any(|b| b[i].norm() > far))
                .count();
            assert!(
                beyond <= 60,
                "{beyond} of {} gains beyond R = {far}",
                rl.gains.len()
            );
            assert!(rl.gains.len() < 2000, "{} gains", rl.gains.len());
            assert!(
                rl.gains.contains(&1.0),
                "the locus lands on the gain at infinity"
            );
            let bd: Vec<f64> = if n == 4 { b_den.to_vec() } else { b0.to_vec() };
            let (den, num) = (
                diag_numerator(&lambda, &bd, &c, d[0]),
                diag_numerator(&lambda, &b_num, &c, d[1]),
            );
            for (idx, &k) in rl.gains.iter().enumerate() {
                let col: Vec<C64> = rl.branches.iter().map(|b| b[idx]).collect();
                let nan = col.iter().filter(|z| !finite(z)).count();
                if k == 1.0 {
                    assert_eq!(nan, 1, "one root at infinity at k*: {col:?}");
                    continue;
                }
                assert_eq!(nan, 0, "k = {k}: {col:?}");
                // Against the roots of den + k·num (companion matrix), as sets.
                let want = den.add_scaled(&num, k).roots().unwrap();
                assert_eq!(want.len(), n);
                let got = match_to(&want, col.clone());
                for (g, w) in got.iter().zip(&want) {
                    assert!(
                        (g - w).norm() <= 1e-7 * (1.0 + w.norm()),
                        "k = {k}: {g} vs {w}"
                    );
                }
            }
            // Continuous and smooth within the far radius: consecutive points close.
            for b in &rl.branches {
                for w in b.windows(2) {
                    if finite(&w[0]) && finite(&w[1]) && w[0].norm().max(w[1].norm()) <= far {
                        assert!((w[1] - w[0]).norm() <= 0.011 * (1.0 + w[0].norm()), "{w:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn fixed_gain_roots_solve_the_polynomial() {
        // (s+0.4735±j1.18)(s+0.4435±j6.02) + k·(s+1)(s+3), k up to 20.
        let den = Poly::from_roots(
            1.0,
            &[
                C64::new(-0.4734, 1.1819),
                C64::new(-0.4734, -1.1819),
                C64::new(-0.4435, 6.0212),
                C64::new(-0.4435, -6.0212),
            ],
        );
        let num = Poly::new(vec![3.0, 4.0, 1.0]);
        let gains: Vec<f64> = (0..200).map(|k| k as f64 * 0.1).collect();
        let out = roots_at_gains(&den, &num, &gains).unwrap();
        for (k, r) in gains.iter().zip(&out) {
            let p = den.add_scaled(&num, *k);
            let mut got = r.clone();
            crate::core::lti::linalg::sort_roots(&mut got);
            for (a, b) in got.iter().zip(p.roots().unwrap().iter()) {
                assert!(
                    (a - b).norm() < 1e-9 * (1.0 + b.norm()),
                    "k = {k}: {a} vs {b}"
                );
            }
        }
        // Branches continuous.
        for w in out.windows(2) {
            for (a, b) in w[0].iter().zip(&w[1]) {
                assert!((a - b).norm() < 0.5);
            }
        }
    }
}
