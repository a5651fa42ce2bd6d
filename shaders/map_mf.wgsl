// Model-following (LTR) design map (f32): one invocation per grid point (ρ, q_ltr).
//
// Per point the loop at the plant input is L(jω) = K(jω)·G(jω) with the LTR compensator
// K(s) = K_x (sI − A_k)⁻¹ L_q, A_k = (A − B·K_x) − L_q·C_y. K_x (per ρ) and the Kalman gain L_q
// (per q) are solved on the CPU in f64 and uploaded as f32 together with A − B·K_x and L_q·C_y
// (one rounding each); G(jω_k) is a CPU table, and between grid points G comes from its modal
// form D + Σ R_k/(s − λ_k). Per frequency the n×n complex system (jωI − A_k)·X = L_q is solved
// by Gaussian elimination with row equilibration by powers of two and partial pivoting,
// Smith's complex division (Smith 1962) in the back substitution; then
// σ_min[I + L⁻¹] = |det(I + L)| / σ_max[L + det(L)·I] (scaled closed-form 2×2 singular value).
// The best grid local minima (within 5 % of the grid minimum, at most 3) of the τ bound
// 2·asin(σ/2)/ω and of σ are refined by golden-section search in ln ω (Kiefer 1953).
// Closed-loop stability and the modes (state-feedback ∪ observer poles) stay on the CPU.
// Mirrors src/core/map.rs (MfMapData, the f64 CPU twin) and src/gpu/map.rs (the Pod structs).

struct Params {
    nx: u32,
    ny: u32,
    n_freq: u32,
    n_poles: u32,
    n: u32,        // plant states (≤ MAXN)
    rho_is_x: u32, // 1: ρ on x, q on y
    stride: u32,   // invocations per dispatch row (workgroups along x × 64)
    pad0: u32,
    d00: f32,
    d01: f32,
    d10: f32,
    d11: f32,
};

struct FreqSample {
    g00: vec2<f32>,
    g01: vec2<f32>,
    g10: vec2<f32>,
    g11: vec2<f32>,
    det_g: vec2<f32>, // unused here (shared layout with the classical pipeline)
    omega: vec2<f32>, // (ω, ln ω)
};

struct Pole {
    lambda: vec2<f32>,
    r00: vec2<f32>,
    r01: vec2<f32>,
    r10: vec2<f32>,
    r11: vec2<f32>,
};

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> freq: array<FreqSample>;
@group(0) @binding(2) var<storage, read> poles: array<Pole>;
// per ρ: A − B·K_x (n×n, row-major), then K_x (2×n, row-major)
@group(0) @binding(3) var<storage, read> rho_data: array<f32>;
// per q: L_q·C_y (n×n, row-major), then L_q (n×2, row-major)
@group(0) @binding(4) var<storage, read> q_data: array<f32>;
// (τ bound min, its ω, σ min, its ω); values ≥ 1e38 mean "none"
@group(0) @binding(5) var<storage, read_write> out: array<vec4<f32>>;

const BIG: f32 = 3.0e38;
const MAXN: u32 = 8u;
const N_CAND: u32 = 3u;
const REFINE_WITHIN: f32 = 1.05;
const GOLDEN_ITERS: u32 = 32u;

// This invocation's compensator data.
var<private> ak: array<f32, 64>;  // A_k, row-major (stride MAXN)
var<private> kx: array<f32, 16>;  // K_x, 2 × MAXN
var<private> lq: array<f32, 16>;  // L_q, MAXN × 2

fn cmul(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

fn conj(a: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(a.x, -a.y);
}

// Smith (1962): a / b without forming |b|².
fn cdiv(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    if (abs(b.x) >= abs(b.y)) {
        let r = b.y / b.x;
        let d = b.x + b.y * r;
        return vec2<f32>((a.x + a.y * r) / d, (a.y - a.x * r) / d);
    }
    let r = b.x / b.y;
    let d = b.x * r + b.y;
    return vec2<f32>((a.x * r + a.y) / d, (a.y * r - a.x) / d);
}

// |a| with scaling (no overflow of the squares).
fn cabs(a: vec2<f32>) -> f32 {
    let m = max(abs(a.x), abs(a.y));
    if (m == 0.0) {
        return 0.0;
    }
    let u = a / m;
    return m * sqrt(dot(u, u));
}

fn sigma_max2(a0: vec2<f32>, b0: vec2<f32>, c0: vec2<f32>, d0: vec2<f32>) -> f32 {
    let s = max(max(max(abs(a0.x), abs(a0.y)), max(abs(b0.x), abs(b0.y))),
                max(max(abs(c0.x), abs(c0.y)), max(abs(d0.x), abs(d0.y))));
    if (s == 0.0) {
        return 0.0;
    }
    let a = a0 / s;
    let b = b0 / s;
    let c = c0 / s;
    let d = d0 / s;
    let p = dot(a, a) + dot(b, b);
    let t = dot(c, c) + dot(d, d);
    let r = cmul(a, conj(c)) + cmul(b, conj(d));
    let lam = 0.5 * (p + t) + cabs(vec2<f32>(0.5 * (p - t), cabs(r)));
    return s * sqrt(lam);
}

// asin on [0, 1] to ~1 ulp: the built-in asin may be far less accurate (Vulkan allows
// errors of order 1e-4 for the trigonometric built-ins, and lavapipe shows them). Maclaurin
// series on [0, 1/2] (15 terms, truncation < 1e-10), and asin x = π/2 − 2·asin(√((1−x)/2))
// above.
fn asin_series(x: f32) -> f32 {
    let c = array<f32, 15>(1.0, 1.6666666667e-01, 7.5e-02, 4.4642857143e-02, 3.0381944444e-02,
        2.2372159091e-02, 1.7352764423e-02, 1.396484375e-02, 1.1551800896e-02, 9.7616095292e-03,
        8.3903358096e-03, 7.3125258736e-03, 6.4472103119e-03, 5.7400376708e-03, 5.1533096823e-03);
    let x2 = x * x;
    var acc = c[14];
    for (var i = 13; i >= 0; i = i - 1) {
        acc = acc * x2 + c[i];
    }
    return x * acc;
}

fn asin_accurate(x: f32) -> f32 {
    if (x <= 0.5) {
        return asin_series(x);
    }
    return 1.5707963268 - 2.0 * asin_series(sqrt(0.5 * (1.0 - x)));
}

fn tau_of(sigma: f32, omega: f32) -> f32 {
    if (sigma < 2.0) {
        return 2.0 * asin_accurate(0.5 * sigma) / omega;
    }
    return BIG;
}

// K(jω) = K_x (jωI − A_k)⁻¹ L_q (2×2, row-major).
fn comp_at(w: f32) -> array<vec2<f32>, 4> {
    let n = params.n;
    let st = MAXN + 2u;
    // Work space: [jωI − A_k | L_q], row-major, stride MAXN + 2.
    var wk: array<vec2<f32>, 80>;
    for (var i = 0u; i < n; i = i + 1u) {
        var mx = 0.0;
        for (var j = 0u; j < n; j = j + 1u) {
            var e = vec2<f32>(-ak[i * MAXN + j], 0.0);
            if (i == j) {
                e.y = w;
            }
            wk[i * st + j] = e;
            mx = max(mx, max(abs(e.x), abs(e.y)));
        }
        wk[i * st + n] = vec2<f32>(lq[i * 2u], 0.0);
        wk[i * st + n + 1u] = vec2<f32>(lq[i * 2u + 1u], 0.0);
        // Row equilibration by a power of two (exact).
        var sc = 1.0;
        if (mx > 0.0) {
            sc = exp2(-floor(log2(mx)));
        }
        for (var j = 0u; j < n + 2u; j = j + 1u) {
            wk[i * st + j] = sc * wk[i * st + j];
        }
    }
    // Forward elimination with partial pivoting.
    for (var c = 0u; c < n; c = c + 1u) {
        var pr = c;
        var best = 0.0;
        for (var i = c; i < n; i = i + 1u) {
            let v = cabs(wk[i * st + c]);
            if (v > best) {
                best = v;
                pr = i;
            }
        }
        if (pr != c) {
            for (var j = c; j < n + 2u; j = j + 1u) {
                let t = wk[c * st + j];
                wk[c * st + j] = wk[pr * st + j];
                wk[pr * st + j] = t;
            }
        }
        let piv = wk[c * st + c];
        if (best > 0.0) {
            for (var i = c + 1u; i < n; i = i + 1u) {
                let f = cdiv(wk[i * st + c], piv);
                for (var j = c + 1u; j < n + 2u; j = j + 1u) {
                    wk[i * st + j] = wk[i * st + j] - cmul(f, wk[c * st + j]);
                }
            }
        }
    }
    // Back substitution (both right-hand sides), X overwrites the right-hand side columns.
    for (var ii = 0u; ii < n; ii = ii + 1u) {
        let i = n - 1u - ii;
        for (var r = 0u; r < 2u; r = r + 1u) {
            var acc = wk[i * st + n + r];
            for (var j = i + 1u; j < n; j = j + 1u) {
                acc = acc - cmul(wk[i * st + j], wk[j * st + n + r]);
            }
            wk[i * st + n + r] = cdiv(acc, wk[i * st + i]);
        }
    }
    var k: array<vec2<f32>, 4>;
    for (var o = 0u; o < 2u; o = o + 1u) {
        for (var r = 0u; r < 2u; r = r + 1u) {
            var acc = vec2<f32>(0.0, 0.0);
            for (var j = 0u; j < n; j = j + 1u) {
                acc = acc + kx[o * MAXN + j] * wk[j * st + n + r];
            }
            k[o * 2u + r] = acc;
        }
    }
    return k;
}

// σ_min[I + L⁻¹] for L = K·G.
fn sigma_of(k: array<vec2<f32>, 4>, g00: vec2<f32>, g01: vec2<f32>, g10: vec2<f32>, g11: vec2<f32>) -> f32 {
    let l00 = cmul(k[0], g00) + cmul(k[1], g10);
    let l01 = cmul(k[0], g01) + cmul(k[1], g11);
    let l10 = cmul(k[2], g00) + cmul(k[3], g10);
    let l11 = cmul(k[2], g01) + cmul(k[3], g11);
    let det_l = cmul(l00, l11) - cmul(l01, l10);
    let det_ipl = vec2<f32>(1.0, 0.0) + l00 + l11 + det_l;
    let smax = sigma_max2(l00 + det_l, l01, l10, l11 + det_l);
    if (smax == 0.0) {
        return BIG;
    }
    return cabs(det_ipl) / smax;
}

// σ at any frequency: G from the modal form.
fn sigma_at(omega: f32) -> f32 {
    let s = vec2<f32>(0.0, omega);
    var g00 = vec2<f32>(params.d00, 0.0);
    var g01 = vec2<f32>(params.d01, 0.0);
    var g10 = vec2<f32>(params.d10, 0.0);
    var g11 = vec2<f32>(params.d11, 0.0);
    for (var i = 0u; i < params.n_poles; i = i + 1u) {
        let p = poles[i];
        let inv = cdiv(vec2<f32>(1.0, 0.0), s - p.lambda);
        g00 = g00 + cmul(p.r00, inv);
        g01 = g01 + cmul(p.r01, inv);
        g10 = g10 + cmul(p.r10, inv);
        g11 = g11 + cmul(p.r11, inv);
    }
    return sigma_of(comp_at(omega), g00, g01, g10, g11);
}

// which = 0: the τ bound; which = 1: σ.
fn objective(which: u32, ln_w: f32) -> f32 {
    let w = exp(ln_w);
    let s = sigma_at(w);
    if (which == 0u) {
        return tau_of(s, w);
    }
    return s;
}

// Golden-section search in ln ω over [lo, hi]; returns (ln ω*, f(ω*)).
fn golden(which: u32, lo: f32, hi: f32) -> vec2<f32> {
    let g = 0.6180339887;
    var a = lo;
    var b = hi;
    var c = b - g * (b - a);
    var d = a + g * (b - a);
    var fc = objective(which, c);
    var fd = objective(which, d);
    for (var it = 0u; it < GOLDEN_ITERS; it = it + 1u) {
        if (fc < fd) {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = objective(which, c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = objective(which, d);
        }
    }
    let x = 0.5 * (a + b);
    return vec2<f32>(x, objective(which, x));
}

struct Cands {
    v: array<f32, 3>,
    k: array<u32, 3>,
};

fn cands_new() -> Cands {
    var c: Cands;
    for (var i = 0u; i < N_CAND; i = i + 1u) {
        c.v[i] = BIG;
        c.k[i] = 0u;
    }
    return c;
}

// Inserts a grid local minimum (value v at index k), keeping the best N_CAND sorted.
fn cands_push(c: ptr<function, Cands>, v: f32, k: u32) {
    if (!(v < 0.5 * BIG)) {
        return;
    }
    var pos = N_CAND;
    for (var i = 0u; i < N_CAND; i = i + 1u) {
        if (pos == N_CAND && v < (*c).v[i]) {
            pos = i;
        }
    }
    if (pos == N_CAND) {
        return;
    }
    for (var j = N_CAND - 1u; j > pos; j = j - 1u) {
        (*c).v[j] = (*c).v[j - 1u];
        (*c).k[j] = (*c).k[j - 1u];
    }
    (*c).v[pos] = v;
    (*c).k[pos] = k;
}

// Refines the candidates; returns (ω*, f*) with f* = BIG when there is none.
fn refine(which: u32, c: Cands) -> vec2<f32> {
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
        let r = golden(which, lo, hi);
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

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let idx = gid.x + gid.y * params.stride;
    let total = params.nx * params.ny;
    if (idx >= total) {
        return;
    }
    let ix = idx % params.nx;
    let iy = idx / params.nx;
    var ir = iy;
    var iq = ix;
    if (params.rho_is_x == 1u) {
        ir = ix;
        iq = iy;
    }
    let n = params.n;
    let per = n * n + 2u * n;
    let rb = ir * per;
    let qb = iq * per;
    for (var i = 0u; i < n; i = i + 1u) {
        for (var j = 0u; j < n; j = j + 1u) {
            ak[i * MAXN + j] = rho_data[rb + i * n + j] - q_data[qb + i * n + j];
        }
        kx[i] = rho_data[rb + n * n + i];
        kx[MAXN + i] = rho_data[rb + n * n + n + i];
        lq[i * 2u] = q_data[qb + n * n + 2u * i];
        lq[i * 2u + 1u] = q_data[qb + n * n + 2u * i + 1u];
    }

    // Grid sweep with on-the-fly local-minimum detection.
    var ct = cands_new();
    var cs = cands_new();
    var t_prev2 = BIG;
    var t_prev = BIG;
    var s_prev2 = BIG;
    var s_prev = BIG;
    let nf = params.n_freq;
    for (var i = 0u; i < nf; i = i + 1u) {
        let f = freq[i];
        let s = sigma_of(comp_at(f.omega.x), f.g00, f.g01, f.g10, f.g11);
        let t = tau_of(s, f.omega.x);
        if (i >= 1u) {
            if (t_prev <= t_prev2 && t_prev <= t) {
                cands_push(&ct, t_prev, i - 1u);
            }
            if (s_prev <= s_prev2 && s_prev <= s) {
                cands_push(&cs, s_prev, i - 1u);
            }
        }
        t_prev2 = t_prev;
        t_prev = t;
        s_prev2 = s_prev;
        s_prev = s;
    }
    // The last grid point (its right neighbour is +∞).
    if (t_prev <= t_prev2) {
        cands_push(&ct, t_prev, nf - 1u);
    }
    if (s_prev <= s_prev2) {
        cands_push(&cs, s_prev, nf - 1u);
    }
    let rt = refine(0u, ct);
    let rs = refine(1u, cs);
    out[idx] = vec4<f32>(rt.y, rt.x, rs.y, rs.x);
}
