//! Root loci: roots of `den(s) + k·num(s)` versus a scalar gain k (Evans 1950), and
//! parametric loci of closed-loop poles versus a design parameter (the LQR's ρ).
//!
//! The gain is stepped adaptively: a step is halved when some root moves more than
//! [`MAX_MOVE`] of its own scale (1 + |root|, so both the short-period and the aeroelastic
//! regions get smooth curves), and doubled when all move less than a quarter of that.
//! Roots at each step come from the Aberth–Ehrlich iteration warm-started at the previous
//! step's roots ([`Poly::roots_from`]), which keeps the branches continuous and ordered;
//! breakaway points are the roots of `den′·num − den·num′` with a real gain in range;
//! asymptotes have the centroid (Σp − Σz)/(n_p − n_z).

use super::linalg::C64;
use super::poly::{aberth_from, match_to, Poly};
use crate::core::error::{numerical, CoreResult};

/// Largest relative root displacement accepted in one gain step.
pub const MAX_MOVE: f64 = 0.01;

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
    /// The gains, monotone from the start to the end of the range (current gain included).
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

/// The root locus of `den + k·num` for k from `gain_range.0` to `gain_range.1`,
/// with the closed-loop poles at `current_gain` (which is added to the swept gains when
/// inside the range).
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
    let span = k1 - k0;
    let mut gains = vec![k0];
    let mut first = roots_padded(&den.add_scaled(num, k0), n, None)?;
    crate::core::lti::linalg::sort_roots(&mut first);
    let mut cols: Vec<Vec<C64>> = vec![first];
    let mut dk = span / 100.0;
    let dk_max = span / 40.0;
    let dk_min = span * 1e-7;
    let mut k = k0;
    let mut guard = 0;
    let inside = (current_gain - k0) * (current_gain - k1) < 0.0;
    let mut current_done = !inside;
    while (k1 - k) * span.signum() > 0.0 && guard < 5000 {
        guard += 1;
        let mut step = dk;
        if (k + step - k1) * span.signum() > 0.0 {
            step = k1 - k;
        }
        // land exactly on the current gain once
        if !current_done && (k + step - current_gain) * span.signum() >= 0.0 {
            step = current_gain - k;
        }
        let prev = cols.last().cloned().unwrap_or_default();
        let cand = roots_padded(&den.add_scaled(num, k + step), n, Some(&prev))?;
        let mv = prev
            .iter()
            .zip(&cand)
            .filter(|(a, b)| finite(a) && finite(b))
            .map(|(a, b)| (a - b).norm() / (1.0 + a.norm().min(b.norm())))
            .fold(0.0f64, f64::max);
        if mv > MAX_MOVE && step.abs() > dk_min.abs() {
            dk = step * 0.5;
            continue;
        }
        k += step;
        if !current_done && (k - current_gain).abs() <= 1e-15 * (1.0 + current_gain.abs()) {
            k = current_gain;
            current_done = true;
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
        assert!(rl.gains.contains(&2.0));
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
