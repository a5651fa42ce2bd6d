// Model-following (LTR) design map (f32), in three passes (entry points) over one bind group;
// src/gpu/map.rs prepends map_common.wgsl (complex arithmetic, asin, τ bound, Cands).
//
// Per grid point (ρ, q_ltr) the loop at the plant input is L(jω) = K(jω)·G(jω) with the LTR
// compensator K(s) = K_x (sI − A_k)⁻¹ L_q, A_k = (A − B·K_x) − L_q·C_y. K_x (per ρ) and the
// Kalman gain L_q (per q) are solved on the CPU in f64 and uploaded as f32 together with
// A − B·K_x (one rounding each) and C_y; G(jω_k) is a CPU table, and between grid points G
// comes from its modal form D + Σ R_k/(s − λ_k). The compensator is evaluated through the
// matrix inversion lemma, K = K_x·Φ·(I + C_y·Φ)⁻¹ with Φ = M⁻¹·L_q, M = jωI − (A − B·K_x):
// forming jωI − A_k directly cancels terms of order |L_q| ~ q (relative errors ~q·2⁻²⁴,
// 1.5e-3 in τ_max at q = 10⁴), while M stays of order one and the large L_q only scales Φ.
// The n×n complex system M·Φ = L_q is solved by Gaussian elimination with row equilibration
// by powers of two and partial pivoting, Smith's complex division (Smith 1962) in the back
// substitution, the 2×2 inverse in closed form; then σ_min[I + L⁻¹] = |det(I + L)| /
// σ_max[L + det(L)·I] (scaled closed-form 2×2 singular value).
//
// Why three passes: lavapipe (Mesa's gallivm) stops every loop of an invocation once the
// invocation has taken LP_MAX_TGSI_LOOP_ITERATIONS = 65 535 loop back-edges in total (one
// limiter shared by all loops; a SIMD batch counts the iterations of its longest lane). One
// σ evaluation (`comp_at` + the modal form of G) takes, for n states,
//   2n² + 3n                                  building [jωI − A_k | L_q],
//   n + n(n+1)/2 + n(n+5)/2 + n(n−1)/2
//     + (n−1)n(2n−1)/6 + n(n−1)                 elimination (pivot search, swap, update),
//   3n + n(n−1)                               back substitution, 6 + 4n for K_x·Φ, C_y·Φ,
//   n_poles                                   G from its modal form,
// back-edges: 598 for n = n_poles = MAX_MF_STATES = 8. Loading a point's data takes n + n².
// Hence
//   `sweep`      one invocation per (point, chunk of CHUNK = 16 frequencies): σ at each grid
//                frequency of the chunk into `sigma` — ≤ 72 + 16·(1 + 590) ≈ 9 550
//                back-edges;
//   `candidates` one invocation per point: the τ bound 2·asin(σ/2)/ω from `sigma` and the best
//                3 grid local minima (within 5 % of the grid minimum) of the τ bound and of σ
//                into `cands` — one back-edge per frequency (n_freq ≤ MAX_MF_FREQ = 16 384 on
//                this path; asin and the candidate insertion are loop-free);
//   `refine`     one invocation per (point, objective, candidate): golden-section search in
//                ln ω (Kiefer 1953) between the candidate's grid neighbours, GOLDEN_ITERS + 3 =
//                35 evaluations — ≤ 72 + 32 + 35·598 ≈ 21 040 back-edges;
// all well under the budget. The host takes the best of the three refined candidates per
// objective. Closed-loop
// stability and the modes (state-feedback ∪ observer poles) stay on the CPU.
// Mirrors src/core/design/map/model_following.rs (MfMapData, the f64 CPU twin) and
// src/gpu/map.rs (the Pod structs).

struct Params {
    nx: u32,
    ny: u32,
    n_freq: u32,
    n_poles: u32,
    n: u32,        // plant states (≤ MAXN)
    rho_is_x: u32, // 1: ρ on x, q on y
    first: u32,    // first grid point of this batch (row-major, x fastest)
    count: u32,    // grid points in this batch
    n_chunks: u32, // frequency chunks per point: ceil(n_freq / CHUNK)
    pad0: u32,
    pad1: u32,
    pad2: u32,
    d00: f32,
    d01: f32,
    d10: f32,
    d11: f32,
    cy: array<vec4<f32>, 4>, // C_y (2 × MAXN, row-major, zero-padded)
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

// One grid local minimum: value (BIG: empty slot) and frequency index.
struct Candidate {
    v: f32,
    k: u32,
};

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> freq: array<FreqSample>;
@group(0) @binding(2) var<storage, read> poles: array<Pole>;
// per ρ: A − B·K_x (n×n, row-major), then K_x (2×n, row-major)
@group(0) @binding(3) var<storage, read> rho_data: array<f32>;
// per q: L_q (n×2, row-major)
@group(0) @binding(4) var<storage, read> q_data: array<f32>;
// σ on the grid, this batch: [batch-local point · n_freq + k] (written by `sweep`)
@group(0) @binding(5) var<storage, read_write> sigma: array<f32>;
// per batch-local point: 3 τ-bound candidates, then 3 σ candidates (written by `candidates`)
@group(0) @binding(6) var<storage, read_write> cands: array<Candidate>;
// per batch-local point: 3 refined τ-bound minima, then 3 refined σ minima, each (ω, value), value BIG
// when the slot is empty (written by `refine`, read back by the host)
@group(0) @binding(7) var<storage, read_write> refined: array<vec2<f32>>;

const MAXN: u32 = 8u;
const CHUNK: u32 = 16u;
const WG: u32 = 64u;

// This invocation's compensator data.
var<private> abk: array<f32, 64>; // A − B·K_x, row-major (stride MAXN)
var<private> kx: array<f32, 16>;  // K_x, 2 × MAXN
var<private> lq: array<f32, 16>;  // L_q, MAXN × 2

// Flat invocation index of a 2-D dispatch of 64-wide workgroups.
fn flat_index(gid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return gid.x + gid.y * nwg.x * WG;
}

// Loads the compensator of grid point `p` (global index) into ak, kx, lq.
fn load_point(p: u32) {
    let ix = p % params.nx;
    let iy = p / params.nx;
    var ir = iy;
    var iq = ix;
    if (params.rho_is_x == 1u) {
        ir = ix;
        iq = iy;
    }
    let n = params.n;
    let rb = ir * (n * n + 2u * n);
    let qb = iq * 2u * n;
    for (var i = 0u; i < n; i = i + 1u) {
        for (var j = 0u; j < n; j = j + 1u) {
            abk[i * MAXN + j] = rho_data[rb + i * n + j];
        }
        kx[i] = rho_data[rb + n * n + i];
        kx[MAXN + i] = rho_data[rb + n * n + n + i];
        lq[i * 2u] = q_data[qb + 2u * i];
        lq[i * 2u + 1u] = q_data[qb + 2u * i + 1u];
    }
}

// C_y[o][j].
fn cy_at(o: u32, j: u32) -> f32 {
    let f = o * MAXN + j;
    return params.cy[f / 4u][f % 4u];
}

// K(jω) = K_x (jωI − A_k)⁻¹ L_q = K_x·Φ·(I + C_y·Φ)⁻¹, Φ = (jωI − (A − B·K_x))⁻¹ L_q
// (2×2, row-major).
fn comp_at(w: f32) -> array<vec2<f32>, 4> {
    let n = params.n;
    let st = MAXN + 2u;
    // Work space: [jωI − (A − B·K_x) | L_q], row-major, stride MAXN + 2.
    var wk: array<vec2<f32>, 80>;
    for (var i = 0u; i < n; i = i + 1u) {
        var mx = 0.0;
        for (var j = 0u; j < n; j = j + 1u) {
            var e = vec2<f32>(-abk[i * MAXN + j], 0.0);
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
    // Back substitution (both right-hand sides), Φ overwrites the right-hand side columns.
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
    // T = K_x·Φ and I + P, P = C_y·Φ.
    var t: array<vec2<f32>, 4>;
    var ip: array<vec2<f32>, 4>;
    for (var o = 0u; o < 2u; o = o + 1u) {
        for (var r = 0u; r < 2u; r = r + 1u) {
            var acc_t = vec2<f32>(0.0, 0.0);
            var acc_p = vec2<f32>(select(0.0, 1.0, o == r), 0.0);
            for (var j = 0u; j < n; j = j + 1u) {
                let phi = wk[j * st + n + r];
                acc_t = acc_t + kx[o * MAXN + j] * phi;
                acc_p = acc_p + cy_at(o, j) * phi;
            }
            t[o * 2u + r] = acc_t;
            ip[o * 2u + r] = acc_p;
        }
    }
    // K = T·(I + P)⁻¹ = T·adj(I + P) / det(I + P).
    let det = cmul(ip[0], ip[3]) - cmul(ip[1], ip[2]);
    var k: array<vec2<f32>, 4>;
    k[0] = cdiv(cmul(t[0], ip[3]) - cmul(t[1], ip[2]), det);
    k[1] = cdiv(cmul(t[1], ip[0]) - cmul(t[0], ip[1]), det);
    k[2] = cdiv(cmul(t[2], ip[3]) - cmul(t[3], ip[2]), det);
    k[3] = cdiv(cmul(t[3], ip[0]) - cmul(t[2], ip[1]), det);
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

// Pass 1: σ at the grid frequencies of one (point, chunk).
@compute @workgroup_size(64)
fn sweep(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let idx = flat_index(gid, nwg);
    if (idx >= params.count * params.n_chunks) {
        return;
    }
    let lp = idx / params.n_chunks;
    let k0 = (idx % params.n_chunks) * CHUNK;
    let k1 = min(k0 + CHUNK, params.n_freq);
    load_point(params.first + lp);
    for (var k = k0; k < k1; k = k + 1u) {
        let f = freq[k];
        sigma[lp * params.n_freq + k] =
            sigma_of(comp_at(f.omega.x), f.g00, f.g01, f.g10, f.g11);
    }
}

// Pass 2: the grid local minima of the τ bound and of σ of one point.
@compute @workgroup_size(64)
fn candidates(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let lp = flat_index(gid, nwg);
    if (lp >= params.count) {
        return;
    }
    var mins = minima_new();
    let nf = params.n_freq;
    let base = lp * nf;
    for (var i = 0u; i < nf; i = i + 1u) {
        let s = sigma[base + i];
        minima_step(&mins, i, s, tau_of(s, freq[i].omega.x));
    }
    minima_finish(&mins, nf);
    let ct = mins.ct;
    let cs = mins.cs;
    let o = lp * 6u;
    cands[o] = Candidate(ct.v.x, ct.k.x);
    cands[o + 1u] = Candidate(ct.v.y, ct.k.y);
    cands[o + 2u] = Candidate(ct.v.z, ct.k.z);
    cands[o + 3u] = Candidate(cs.v.x, cs.k.x);
    cands[o + 4u] = Candidate(cs.v.y, cs.k.y);
    cands[o + 5u] = Candidate(cs.v.z, cs.k.z);
}

// Pass 3: golden-section refinement of one candidate of one objective of one point (only
// candidates within REFINE_WITHIN of the best grid minimum); (ω*, f*), or the grid value
// when refinement does not improve on it, or (0, BIG) for an empty or skipped slot.
@compute @workgroup_size(64)
fn refine(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let idx = flat_index(gid, nwg);
    if (idx >= params.count * 6u) {
        return;
    }
    let which = (idx % 6u) / 3u;
    let c = cands[idx];
    let lim = cands[idx - idx % 3u].v * REFINE_WITHIN; // the objective's best grid minimum
    var res = vec2<f32>(0.0, BIG);
    if (c.v < 0.5 * BIG && c.v <= lim) {
        load_point(params.first + idx / 6u);
        let kk = c.k;
        let lo = freq[select(kk - 1u, 0u, kk == 0u)].omega.y;
        let hi = freq[min(kk + 1u, params.n_freq - 1u)].omega.y;
        let r = golden(which, lo, hi);
        res = vec2<f32>(exp(r.x), r.y);
        if (!(r.y <= c.v)) {
            res = vec2<f32>(freq[kk].omega.x, c.v);
        }
    }
    refined[idx] = res;
}
