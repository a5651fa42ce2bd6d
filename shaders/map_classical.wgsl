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
// Closed-loop poles: roots of d + k11·n11 + kcf·k11·n12 + k22·n22 + k11·k22·ψ_G by the
// Durand–Kerner (Weierstrass) iteration.
// Mirrors src/core/design/map/classical.rs (the f64 CPU twin) and src/gpu/map.rs (the Pod
// structs).

struct Params {
    nx: u32,
    ny: u32,
    n_freq: u32,
    n_poles: u32,
    x_gain: u32, // 0 = k22, 1 = kcf, 2 = k11
    y_gain: u32,
    n_zeros: u32,
    degree: u32,
    k22: f32,
    kcf: f32,
    k11: f32,
    psi_gain: f32,
    d00: f32,
    d01: f32,
    d10: f32,
    d11: f32,
    stride: u32, // invocations per dispatch row (workgroups along x × 64)
    pad0: u32,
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
    tau: f32,      // < 0: unbounded or unstable
    tau_w: f32,
    sigma: f32,    // ≥ 1e38: infinite
    sigma_w: f32,
    zeta_sp: f32,  // NaN markers are not portable: wn < 0 means "no such mode"
    wn_sp: f32,
    zeta_f1: f32,
    wn_f1: f32,
    stable: u32,
    n_complex: u32,
};

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> freq: array<FreqSample>;
@group(0) @binding(2) var<storage, read> poles: array<Pole>;
@group(0) @binding(3) var<storage, read> zeros: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> char_basis: array<f32>; // 5 × (degree + 1), ascending
@group(0) @binding(5) var<storage, read> axes: array<f32>;       // nx x-values, then ny y-values
@group(0) @binding(6) var<storage, read_write> out: array<PointOut>;

const MAX_DEG: u32 = 8u;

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

fn poly_eval(c: array<f32, 9>, deg: u32, z: vec2<f32>) -> vec2<f32> {
    var acc = vec2<f32>(c[deg], 0.0);
    for (var j = deg; j > 0u; j = j - 1u) {
        acc = cmul(acc, z) + vec2<f32>(c[j - 1u], 0.0);
    }
    return acc;
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let idx = gid.x + gid.y * params.stride;
    let total = params.nx * params.ny;
    if (idx >= total) {
        return;
    }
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

    // Closed-loop characteristic polynomial and its roots (Durand–Kerner).
    let deg = min(params.degree, MAX_DEG);
    let stride_c = params.degree + 1u;
    var c: array<f32, 9>;
    for (var j = 0u; j <= deg; j = j + 1u) {
        c[j] = char_basis[j] + k.k11 * char_basis[stride_c + j] + k.kc * char_basis[2u * stride_c + j]
            + k.k22 * char_basis[3u * stride_c + j] + k.dk * char_basis[4u * stride_c + j];
    }
    let lead = c[deg];
    var radius = 0.0;
    for (var j = 0u; j < deg; j = j + 1u) {
        radius = max(radius, pow(abs(c[j] / lead), 1.0 / f32(deg - j)));
    }
    radius = max(2.0 * radius, 1e-3);
    var z: array<vec2<f32>, 8>;
    for (var j = 0u; j < deg; j = j + 1u) {
        let ang = 6.2831853 * f32(j) / f32(deg) + 0.4;
        z[j] = radius * vec2<f32>(cos(ang), sin(ang));
    }
    for (var it = 0u; it < 200u; it = it + 1u) {
        var moved = 0.0;
        for (var j = 0u; j < deg; j = j + 1u) {
            var den = vec2<f32>(lead, 0.0);
            for (var m = 0u; m < deg; m = m + 1u) {
                if (m != j) {
                    den = cmul(den, z[j] - z[m]);
                }
            }
            let step = cdiv(poly_eval(c, deg, z[j]), den);
            z[j] = z[j] - step;
            moved = max(moved, cabs(step) / max(cabs(z[j]), 1e-20));
        }
        if (moved < 1e-7) {
            break;
        }
    }
    var stable = 1u;
    var wn0 = BIG;
    var z0 = 0.0;
    var wn1 = BIG;
    var z1 = 0.0;
    var nc = 0u;
    for (var j = 0u; j < deg; j = j + 1u) {
        let r = z[j];
        let m = cabs(r);
        if (!(r.x < 0.0)) {
            stable = 0u;
        }
        if (r.y > 1e-4 * m) {
            nc = nc + 1u;
            let zeta = -r.x / m;
            if (m < wn0) {
                wn1 = wn0;
                z1 = z0;
                wn0 = m;
                z0 = zeta;
            } else if (m < wn1) {
                wn1 = m;
                z1 = zeta;
            }
        }
    }

    var o: PointOut;
    o.tau = -1.0;
    o.tau_w = 0.0;
    if (stable == 1u && rt.y < 0.5 * BIG) {
        o.tau = rt.y;
        o.tau_w = rt.x;
    }
    o.sigma = rs.y;
    o.sigma_w = rs.x;
    o.zeta_sp = z0;
    o.wn_sp = select(-1.0, wn0, nc >= 1u);
    o.zeta_f1 = z1;
    o.wn_f1 = select(-1.0, wn1, nc >= 2u);
    o.stable = stable;
    o.n_complex = nc;
    out[idx] = o;
}
