// Shared prelude of the design-map shaders (f32): complex arithmetic, the closed-form 2×2
// singular value, an accurate asin and the delay bound. Not a pipeline of its own:
// src/gpu/map.rs prepends it to map_classical.wgsl and map_mf.wgsl (concat!), so each
// pipeline still compiles from one self-contained source. Loop-free on purpose (lavapipe
// counts every loop back-edge of an invocation against one budget, see src/gpu/map.rs).
// Mirrors the f64 helpers of src/core/design/map/common.rs, src/core/lti/linalg.rs
// (sigma_max_2x2) and src/core/lti/robustness.rs (sigma_min_2x2, tau_bound).

const BIG: f32 = 3.0e38;
const N_CAND: u32 = 3u;
const REFINE_WITHIN: f32 = 1.05;
const GOLDEN_ITERS: u32 = 32u;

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

// σ_max of [[a, b], [c, d]]: √λ_max(MMᴴ), λ_max = (p + t)/2 + hypot((p − t)/2, |r|), after
// scaling by the largest modulus.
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
// series on [0, 1/2] (15 terms, truncation < 1e-10, Horner written out: no loop), and
// asin x = π/2 − 2·asin(√((1−x)/2)) above.
fn asin_series(x: f32) -> f32 {
    let x2 = x * x;
    var acc = 5.1533096823e-03;
    acc = acc * x2 + 5.7400376708e-03;
    acc = acc * x2 + 6.4472103119e-03;
    acc = acc * x2 + 7.3125258736e-03;
    acc = acc * x2 + 8.3903358096e-03;
    acc = acc * x2 + 9.7616095292e-03;
    acc = acc * x2 + 1.1551800896e-02;
    acc = acc * x2 + 1.396484375e-02;
    acc = acc * x2 + 1.7352764423e-02;
    acc = acc * x2 + 2.2372159091e-02;
    acc = acc * x2 + 3.0381944444e-02;
    acc = acc * x2 + 4.4642857143e-02;
    acc = acc * x2 + 7.5e-02;
    acc = acc * x2 + 1.6666666667e-01;
    acc = acc * x2 + 1.0;
    return x * acc;
}

fn asin_accurate(x: f32) -> f32 {
    if (x <= 0.5) {
        return asin_series(x);
    }
    return 1.5707963268 - 2.0 * asin_series(sqrt(0.5 * (1.0 - x)));
}

// The delay bound 2·asin(σ/2)/ω (BIG for σ ≥ 2).
fn tau_of(sigma: f32, omega: f32) -> f32 {
    if (sigma < 2.0) {
        return 2.0 * asin_accurate(0.5 * sigma) / omega;
    }
    return BIG;
}

// The best N_CAND = 3 grid local minima, sorted (v: values, BIG when empty; k: indices).
struct Cands {
    v: vec3<f32>,
    k: vec3<u32>,
};

fn cands_new() -> Cands {
    return Cands(vec3<f32>(BIG), vec3<u32>(0u));
}

// Inserts a grid local minimum (value v at index k), keeping the best three sorted (written
// out for the three slots: no loop).
fn cands_push(c: ptr<function, Cands>, v: f32, k: u32) {
    if (!(v < 0.5 * BIG)) {
        return;
    }
    if (v < (*c).v.x) {
        (*c).v = vec3<f32>(v, (*c).v.x, (*c).v.y);
        (*c).k = vec3<u32>(k, (*c).k.x, (*c).k.y);
    } else if (v < (*c).v.y) {
        (*c).v = vec3<f32>((*c).v.x, v, (*c).v.y);
        (*c).k = vec3<u32>((*c).k.x, k, (*c).k.y);
    } else if (v < (*c).v.z) {
        (*c).v.z = v;
        (*c).k.z = k;
    }
}

// Grid local-minimum detection of the τ bound and of σ along a frequency sweep: feed each grid
// point in order with minima_step, then call minima_finish (the last point's right neighbour
// is +∞). No loop of its own.
struct Minima {
    ct: Cands,
    cs: Cands,
    t_prev2: f32,
    t_prev: f32,
    s_prev2: f32,
    s_prev: f32,
};

fn minima_new() -> Minima {
    return Minima(cands_new(), cands_new(), BIG, BIG, BIG, BIG);
}

fn minima_step(m: ptr<function, Minima>, i: u32, s: f32, t: f32) {
    // Local copies of the lists: naga 30's SPIR-V writer rejects `&(*m).ct`.
    var ct = (*m).ct;
    var cs = (*m).cs;
    if (i >= 1u) {
        if ((*m).t_prev <= (*m).t_prev2 && (*m).t_prev <= t) {
            cands_push(&ct, (*m).t_prev, i - 1u);
        }
        if ((*m).s_prev <= (*m).s_prev2 && (*m).s_prev <= s) {
            cands_push(&cs, (*m).s_prev, i - 1u);
        }
    }
    (*m).ct = ct;
    (*m).cs = cs;
    (*m).t_prev2 = (*m).t_prev;
    (*m).t_prev = t;
    (*m).s_prev2 = (*m).s_prev;
    (*m).s_prev = s;
}

fn minima_finish(m: ptr<function, Minima>, n: u32) {
    var ct = (*m).ct;
    var cs = (*m).cs;
    if ((*m).t_prev <= (*m).t_prev2) {
        cands_push(&ct, (*m).t_prev, n - 1u);
    }
    if ((*m).s_prev <= (*m).s_prev2) {
        cands_push(&cs, (*m).s_prev, n - 1u);
    }
    (*m).ct = ct;
    (*m).cs = cs;
}
