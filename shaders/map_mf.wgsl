// Model-following (LTR) design map (f32), in three passes (entry points) over one bind group;
// src/gpu/map.rs prepends map_common.wgsl (complex arithmetic, asin, τ bound, Cands).
//
// Per grid point (ρ, q_ltr) the loop at the plant input is L(jω) = K(jω)·G(jω) with the LTR
// compensator K(s) = K_x (sI − A_k)⁻¹ L_q, A_k = (A − B·K_x) − L_q·C_y. K_x (per ρ) and the
// Kalman gain L_q (per q) are solved on the CPU in f64; G(jω_k) is a CPU table, and between
// grid points G comes from its modal form D + Σ R_k/(s − λ_k). The compensator is evaluated
// through the matrix inversion lemma, K = T·(I + P)⁻¹ with T = K_x·Φ, P = C_y·Φ,
// Φ = (jωI − (A − B·K_x))⁻¹·L_q (forming jωI − A_k directly cancels terms of order |L_q| ~ q:
// relative errors ~q·2⁻²⁴, 1.5e-3 in τ_max at q = 10⁴), and [T; P] in modal form: with
// A − B·K_x = VΛV⁻¹ (one eigen-decomposition per ρ, on the CPU), [T; P] = Σ_j u_j·w_jᵀ/(jω − λ_j),
// u_j = column j of [K_x; C_y]·V (per ρ, `modes`), w_j = row j of V⁻¹·L_q (per point, computed
// on the CPU per batch, `pair_w`) — O(n) per frequency, no n×n solve. Then the 2×2 inverse in
// closed form and σ_min[I + L⁻¹] = |det(I + L)| / σ_max[L + det(L)·I] (scaled closed-form
// 2×2 singular value).
//
// Why three passes: lavapipe (Mesa's gallivm) stops every loop of an invocation once the
// invocation has taken LP_MAX_TGSI_LOOP_ITERATIONS = 65 535 loop back-edges in total (one
// limiter shared by all loops; a SIMD batch counts the iterations of its longest lane). One
// σ evaluation takes n back-edges for K (n = plant states) plus n_poles for G from its modal
// form (none on the grid, where G is tabulated). Hence
//   `sweep`      one invocation per (point, chunk of CHUNK = 16 frequencies): σ at each grid
//                frequency of the chunk into `sigma` — ≤ 16·(n + 1) back-edges;
//   `candidates` one invocation per point: the τ bound 2·asin(σ/2)/ω from `sigma` and the best
//                3 grid local minima (within 5 % of the grid minimum) of the τ bound and of σ
//                into `cands` — one back-edge per frequency (n_freq ≤ MAX_MF_FREQ = 16 384 on
//                this path; asin and the candidate insertion are loop-free);
//   `refine`     one invocation per (point, objective, candidate): golden-section search in
//                ln ω (Kiefer 1953) between the candidate's grid neighbours, GOLDEN_ITERS + 3 =
//                35 evaluations — ≤ 32 + 35·(n + n_poles) back-edges (18 000 at n = 256);
// all well under the budget. The host takes the best of the three refined candidates per
// objective. Closed-loop stability and the modes (state-feedback ∪ observer poles) stay on
// the CPU.
// Mirrors src/core/design/map/model_following.rs (MfMapData, MfModal: the f64 CPU twin) and
// src/gpu/map.rs (the Pod structs).

struct Params {
    nx: u32,
    ny: u32,
    n_freq: u32,
    n_poles: u32,
    n: u32,        // plant states (modes of A − B·K_x per ρ)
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

// One mode of A − B·K_x: λ_j and column j of [K_x; C_y]·V.
struct Mode {
    lambda: vec2<f32>,
    u0: vec2<f32>,
    u1: vec2<f32>,
    u2: vec2<f32>,
    u3: vec2<f32>,
};

// One grid local minimum: value (BIG: empty slot) and frequency index.
struct Candidate {
    v: f32,
    k: u32,
};

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> freq: array<FreqSample>;
@group(0) @binding(2) var<storage, read> poles: array<Pole>;
// per ρ: n modes
@group(0) @binding(3) var<storage, read> modes: array<Mode>;
// per batch-local point: n rows w_j of V⁻¹·L_q, (w_j0, w_j1)
@group(0) @binding(4) var<storage, read> pair_w: array<vec4<f32>>;
// σ on the grid, this batch: [batch-local point · n_freq + k] (written by `sweep`)
@group(0) @binding(5) var<storage, read_write> sigma: array<f32>;
// per batch-local point: 3 τ-bound candidates, then 3 σ candidates (written by `candidates`)
@group(0) @binding(6) var<storage, read_write> cands: array<Candidate>;
// per batch-local point: 3 refined τ-bound minima, then 3 refined σ minima, each (ω, value), value BIG
// when the slot is empty (written by `refine`, read back by the host)
@group(0) @binding(7) var<storage, read_write> refined: array<vec2<f32>>;

const CHUNK: u32 = 16u;
const WG: u32 = 64u;

// Flat invocation index of a 2-D dispatch of 64-wide workgroups.
fn flat_index(gid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return gid.x + gid.y * nwg.x * WG;
}

// The ρ index of grid point `p` (global index).
fn rho_index(p: u32) -> u32 {
    if (params.rho_is_x == 1u) {
        return p % params.nx;
    }
    return p / params.nx;
}

// K(jω) = T·(I + P)⁻¹, [T; P] = Σ_j u_j·w_jᵀ/(jω − λ_j), for batch-local point `lp` (2×2,
// row-major).
fn comp_at(lp: u32, w: f32) -> array<vec2<f32>, 4> {
    let n = params.n;
    let mb = rho_index(params.first + lp) * n;
    let wb = lp * n;
    let s = vec2<f32>(0.0, w);
    var t: array<vec2<f32>, 4>;
    var ip: array<vec2<f32>, 4>;
    ip[0] = vec2<f32>(1.0, 0.0);
    ip[3] = vec2<f32>(1.0, 0.0);
    for (var j = 0u; j < n; j = j + 1u) {
        let m = modes[mb + j];
        let wj = pair_w[wb + j];
        let inv = cdiv(vec2<f32>(1.0, 0.0), s - m.lambda);
        let a0 = cmul(wj.xy, inv);
        let a1 = cmul(wj.zw, inv);
        t[0] = t[0] + cmul(m.u0, a0);
        t[1] = t[1] + cmul(m.u0, a1);
        t[2] = t[2] + cmul(m.u1, a0);
        t[3] = t[3] + cmul(m.u1, a1);
        ip[0] = ip[0] + cmul(m.u2, a0);
        ip[1] = ip[1] + cmul(m.u2, a1);
        ip[2] = ip[2] + cmul(m.u3, a0);
        ip[3] = ip[3] + cmul(m.u3, a1);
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

// σ at any frequency for batch-local point `lp`: G from the modal form.
fn sigma_at(lp: u32, omega: f32) -> f32 {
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
    return sigma_of(comp_at(lp, omega), g00, g01, g10, g11);
}

// which = 0: the τ bound; which = 1: σ.
fn objective(lp: u32, which: u32, ln_w: f32) -> f32 {
    let w = exp(ln_w);
    let s = sigma_at(lp, w);
    if (which == 0u) {
        return tau_of(s, w);
    }
    return s;
}

// Golden-section search in ln ω over [lo, hi]; returns (ln ω*, f(ω*)).
fn golden(lp: u32, which: u32, lo: f32, hi: f32) -> vec2<f32> {
    let g = 0.6180339887;
    var a = lo;
    var b = hi;
    var c = b - g * (b - a);
    var d = a + g * (b - a);
    var fc = objective(lp, which, c);
    var fd = objective(lp, which, d);
    for (var it = 0u; it < GOLDEN_ITERS; it = it + 1u) {
        if (fc < fd) {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = objective(lp, which, c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = objective(lp, which, d);
        }
    }
    let x = 0.5 * (a + b);
    return vec2<f32>(x, objective(lp, which, x));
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
    for (var k = k0; k < k1; k = k + 1u) {
        let f = freq[k];
        sigma[lp * params.n_freq + k] =
            sigma_of(comp_at(lp, f.omega.x), f.g00, f.g01, f.g10, f.g11);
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
        let kk = c.k;
        let lo = freq[select(kk - 1u, 0u, kk == 0u)].omega.y;
        let hi = freq[min(kk + 1u, params.n_freq - 1u)].omega.y;
        let r = golden(idx / 6u, which, lo, hi);
        res = vec2<f32>(exp(r.x), r.y);
        if (!(r.y <= c.v)) {
            res = vec2<f32>(freq[kk].omega.x, c.v);
        }
    }
    refined[idx] = res;
}
