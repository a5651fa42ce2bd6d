// Classical design map (f32): one invocation per grid point of two of k22, kcf, k11.
//
// Per point: L(jω) = K·G(jω), K = [[k11, 0], [kcf·k11, k22]], from a table of G(jω_k) and
// det G(jω_k) computed on the CPU in f64. σ_min[I + L⁻¹] = |1 + tr L + det L| /
// σ_max[L + det(L)·I] (L·adj(I+L) = L + det(L)·I), det L = k11·k22·det G. σ_max of a 2×2
// complex matrix: sqrt((p+t)/2 + hypot((p−t)/2, |r|)) after scaling by the largest modulus.
// Complex division: Smith's algorithm; asin by its series (the built-in is too coarse); these
// helpers, the τ bound and the candidate list come from map_common.wgsl, which src/gpu/map.rs
// prepends. The best grid local minima (within 5 % of the grid minimum, at most 3) of the τ
// bound 2·asin(σ/2)/ω and of σ are refined by golden-section search in ln ω, evaluating G
// from its modal form D + Σ R_k/(s − λ_k) and det G = g·Π(s−z)/Π(s−λ).
// Closed-loop poles (entry point `aberth`, one invocation per point and root, one dispatch per
// sweep, ping-pong buffers): the Aberth–Ehrlich iteration on P(s) = φ(s)·det(I + K·G(s))
// with G in modal form, P′/P = Σ 1/(s − λ_j) + f′/f, f = det M, M = I + K·D + Σ K·R_j/(s − λ_j)
// — O(n) per root and sweep, no polynomial of degree n; the host warm-starts every point from
// its nearest anchor and reads stability and the modes from the roots.
// Mirrors src/core/design/map/classical.rs and poles.rs (the f64 CPU twins) and src/gpu/map.rs
// (the Pod structs).

struct Params {
    nx: u32,
    ny: u32,
    n_freq: u32,
    n_poles: u32,
    x_gain: u32, // 0 = k22, 1 = kcf, 2 = k11
    y_gain: u32,
    n_zeros: u32,
    count: u32, // points of this `aberth` dispatch
    k22: f32,
    kcf: f32,
    k11: f32,
    psi_gain: f32,
    d00: f32,
    d01: f32,
    d10: f32,
    d11: f32,
    stride: u32, // invocations per dispatch row (workgroups along x × 64)
    tiny: f32,   // 1e-8 × the largest |λ|: the scale floor of the convergence test
    pad1: u32,
    pad2: u32,
};

struct FreqSample {
    g00: vec2<f32>,
    g01: vec2<f32>,
    g10: vec2<f32>,
    g11: vec2<f32>,
    det_g: vec2<f32>,
    omega: vec2<f32>, // (ω, ln ω)
};

struct Pole {
    lambda: vec2<f32>,
    r00: vec2<f32>,
    r01: vec2<f32>,
    r10: vec2<f32>,
    r11: vec2<f32>,
};

struct PointOut {
    tau: f32,      // < 0: unbounded (the host applies the stability from the roots)
    tau_w: f32,
    sigma: f32,    // ≥ 1e38: infinite
    sigma_w: f32,
};

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> freq: array<FreqSample>;
@group(0) @binding(2) var<storage, read> poles: array<Pole>;
@group(0) @binding(3) var<storage, read> zeros: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> axes: array<f32>;       // nx x-values, then ny y-values
@group(0) @binding(5) var<storage, read> point_ids: array<u32>;  // grid index per `aberth` point
// Per point and root: (re, im, |last correction|, state: 1 converged, −1 failed, 0 running).
@group(0) @binding(6) var<storage, read> roots_in: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> out: array<PointOut>;
@group(0) @binding(8) var<storage, read_write> roots_out: array<vec4<f32>>;

struct Gains {
    k11: f32,
    kc: f32,   // kcf·k11
    k22: f32,
    dk: f32,   // k11·k22
};

// σ_min[I + L⁻¹] from G and det G.
fn sigma_of(k: Gains, g00: vec2<f32>, g01: vec2<f32>, g10: vec2<f32>, g11: vec2<f32>, det_g: vec2<f32>) -> f32 {
    let l00 = k.k11 * g00;
    let l01 = k.k11 * g01;
    let l10 = k.kc * g00 + k.k22 * g10;
    let l11 = k.kc * g01 + k.k22 * g11;
    let det_l = k.dk * det_g;
    let det_ipl = vec2<f32>(1.0, 0.0) + l00 + l11 + det_l;
    let smax = sigma_max2(l00 + det_l, l01, l10, l11 + det_l);
    if (smax == 0.0) {
        return BIG;
    }
    return cabs(det_ipl) / smax;
}

// σ at any frequency from the modal form.
fn sigma_at(k: Gains, omega: f32) -> f32 {
    let s = vec2<f32>(0.0, omega);
    var g00 = vec2<f32>(params.d00, 0.0);
    var g01 = vec2<f32>(params.d01, 0.0);
    var g10 = vec2<f32>(params.d10, 0.0);
    var g11 = vec2<f32>(params.d11, 0.0);
    var det_g = vec2<f32>(params.psi_gain, 0.0);
    let n = max(params.n_poles, params.n_zeros);
    for (var i = 0u; i < n; i = i + 1u) {
        if (i < params.n_zeros) {
            det_g = cmul(det_g, s - zeros[i]);
        }
        if (i < params.n_poles) {
            let p = poles[i];
            let sp = s - p.lambda;
            let inv = cdiv(vec2<f32>(1.0, 0.0), sp);
            g00 = g00 + cmul(p.r00, inv);
            g01 = g01 + cmul(p.r01, inv);
            g10 = g10 + cmul(p.r10, inv);
            g11 = g11 + cmul(p.r11, inv);
            det_g = cdiv(det_g, sp);
        }
    }
    return sigma_of(k, g00, g01, g10, g11, det_g);
}

// which = 0: the τ bound; which = 1: σ.
fn objective(k: Gains, which: u32, ln_w: f32) -> f32 {
    let w = exp(ln_w);
    let s = sigma_at(k, w);
    if (which == 0u) {
        return tau_of(s, w);
    }
    return s;
}

// Golden-section search in ln ω over [lo, hi]; returns (ln ω*, f(ω*)).
fn golden(k: Gains, which: u32, lo: f32, hi: f32) -> vec2<f32> {
    let g = 0.6180339887;
    var a = lo;
    var b = hi;
    var c = b - g * (b - a);
    var d = a + g * (b - a);
    var fc = objective(k, which, c);
    var fd = objective(k, which, d);
    for (var it = 0u; it < GOLDEN_ITERS; it = it + 1u) {
        if (fc < fd) {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = objective(k, which, c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = objective(k, which, d);
        }
    }
    let x = 0.5 * (a + b);
    return vec2<f32>(x, objective(k, which, x));
}

// Refines the candidates; returns (ω*, f*) with f* = BIG when there is none.
fn refine(k: Gains, which: u32, c: Cands) -> vec2<f32> {
    var best = vec2<f32>(0.0, BIG);
    let n = params.n_freq;
    let lim = c.v[0] * REFINE_WITHIN;
    for (var i = 0u; i < N_CAND; i = i + 1u) {
        let v = c.v[i];
        if (!(v < 0.5 * BIG) || v > lim) {
            continue;
        }
        let kk = c.k[i];
        let lo = freq[select(kk - 1u, 0u, kk == 0u)].omega.y;
        let hi = freq[min(kk + 1u, n - 1u)].omega.y;
        let r = golden(k, which, lo, hi);
        var cand = vec2<f32>(exp(r.x), r.y);
        if (!(r.y <= v)) {
            cand = vec2<f32>(freq[kk].omega.x, v);
        }
        if (cand.y < best.y) {
            best = cand;
        }
    }
    return best;
}

// The gains of grid point `idx`.
fn gains_of(idx: u32) -> Gains {
    let ix = idx % params.nx;
    let iy = idx / params.nx;
    var gains = array<f32, 3>(params.k22, params.kcf, params.k11);
    gains[params.x_gain] = axes[ix];
    gains[params.y_gain] = axes[params.nx + iy];
    var k: Gains;
    k.k22 = gains[0];
    k.k11 = gains[2];
    k.kc = gains[1] * gains[2];
    k.dk = gains[2] * gains[0];
    return k;
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let idx = gid.x + gid.y * params.stride;
    let total = params.nx * params.ny;
    if (idx >= total) {
        return;
    }
    let k = gains_of(idx);

    // Grid sweep with on-the-fly local-minimum detection.
    var mins = minima_new();
    let n = params.n_freq;
    for (var i = 0u; i < n; i = i + 1u) {
        let f = freq[i];
        let s = sigma_of(k, f.g00, f.g01, f.g10, f.g11, f.det_g);
        minima_step(&mins, i, s, tau_of(s, f.omega.x));
    }
    minima_finish(&mins, n);
    let rt = refine(k, 0u, mins.ct);
    let rs = refine(k, 1u, mins.cs);

    var o: PointOut;
    o.tau = -1.0;
    o.tau_w = 0.0;
    if (rt.y < 0.5 * BIG) {
        o.tau = rt.y;
        o.tau_w = rt.x;
    }
    o.sigma = rs.y;
    o.sigma_w = rs.x;
    out[idx] = o;
}

// 1/a, an exact zero nudged by `eps` (the correction is undefined there).
fn cinv_nudged(a: vec2<f32>, eps: f32) -> vec2<f32> {
    if (a.x == 0.0 && a.y == 0.0) {
        return cdiv(vec2<f32>(1.0, 0.0), vec2<f32>(eps, eps));
    }
    return cdiv(vec2<f32>(1.0, 0.0), a);
}

// One Jacobi sweep of the Aberth–Ehrlich iteration for root `i` of point `p` of this dispatch
// (the twin of `modal_aberth` in src/core/design/map/poles.rs, which sweeps Gauss–Seidel in
// f64). K·R_j is formed on the fly: K = [[k11, 0], [kc, k22]].
@compute @workgroup_size(64)
fn aberth(@builtin(global_invocation_id) gid: vec3<u32>) {
    let idx = gid.x + gid.y * params.stride;
    let n = params.n_poles;
    if (idx >= params.count * n) {
        return;
    }
    let p = idx / n;
    let i = idx % n;
    let base = p * n;
    let cur = roots_in[base + i];
    if (cur.w != 0.0) {
        roots_out[base + i] = cur;
        return;
    }
    let k = gains_of(point_ids[p]);
    let zi = cur.xy;
    let size = cabs(zi) + params.tiny;
    let eps = 1e-6 * size;
    var m00 = vec2<f32>(1.0 + k.k11 * params.d00, 0.0);
    var m01 = vec2<f32>(k.k11 * params.d01, 0.0);
    var m10 = vec2<f32>(k.kc * params.d00 + k.k22 * params.d10, 0.0);
    var m11 = vec2<f32>(1.0 + k.kc * params.d01 + k.k22 * params.d11, 0.0);
    var q00 = vec2<f32>(0.0, 0.0);
    var q01 = vec2<f32>(0.0, 0.0);
    var q10 = vec2<f32>(0.0, 0.0);
    var q11 = vec2<f32>(0.0, 0.0);
    var sphi = vec2<f32>(0.0, 0.0);
    for (var j = 0u; j < n; j = j + 1u) {
        let pl = poles[j];
        let t = cinv_nudged(zi - pl.lambda, eps);
        let t2 = cmul(t, t);
        sphi = sphi + t;
        let kr00 = k.k11 * pl.r00;
        let kr01 = k.k11 * pl.r01;
        let kr10 = k.kc * pl.r00 + k.k22 * pl.r10;
        let kr11 = k.kc * pl.r01 + k.k22 * pl.r11;
        m00 = m00 + cmul(kr00, t);
        m01 = m01 + cmul(kr01, t);
        m10 = m10 + cmul(kr10, t);
        m11 = m11 + cmul(kr11, t);
        q00 = q00 - cmul(kr00, t2);
        q01 = q01 - cmul(kr01, t2);
        q10 = q10 - cmul(kr10, t2);
        q11 = q11 - cmul(kr11, t2);
    }
    var o = cur;
    let f = cmul(m00, m11) - cmul(m01, m10);
    if (f.x == 0.0 && f.y == 0.0) {
        o.w = 1.0;
        roots_out[base + i] = o;
        return;
    }
    let fp = cmul(q00, m11) + cmul(m00, q11) - cmul(q01, m10) - cmul(m01, q10);
    let lp = sphi + cdiv(fp, f);
    var rep = vec2<f32>(0.0, 0.0);
    for (var j = 0u; j < n; j = j + 1u) {
        if (j != i) {
            rep = rep + cinv_nudged(zi - roots_in[base + j].xy, eps);
        }
    }
    let w = cinv_nudged(lp - rep, 1e-30);
    let h = cabs(w);
    if (!(h < BIG) || !(h == h)) {
        o.w = -1.0;
        roots_out[base + i] = o;
        return;
    }
    o = vec4<f32>(zi - w, h, 0.0);
    if (h <= 1e-6 * size || (h <= 1e-4 * size && h >= 0.5 * cur.z)) {
        o.w = 1.0;
    }
    roots_out[base + i] = o;
}
