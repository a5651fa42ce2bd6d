#!/usr/bin/env python3
"""Independent numpy/scipy reference for the aeroservo studio.

Written from the conventions of shared/REPRODUCTION.md and the paper only (no Rust code was
read or ported).  For every model file under tests/models/ (plus the shipped paper model) and a
list of design cases it writes tests/reference/<model-stem>.json with open-loop poles,
transmission zeros, and per design case the closed-loop poles, stability, sigma_min of
I + L(jw)^-1 at the plant input, the sigma-bound tau_max and the exact common-delay margin.

Methods (brute force on purpose):
  * frequency response: a dense LU solve of (jwI - A) X = B at every frequency
    (numpy batched), no modal or Hessenberg shortcut;
  * sigma_min[I + L^-1] = 1 / sigma_max[T], T = L (I + L)^-1, by np.linalg.svd; at the refined
    minima T is also evaluated from a closed-loop (sensitivity) realization, T = I - S(jw),
    which stays finite at open-loop poles on the imaginary axis, and for small models in 40-digit
    mpmath arithmetic;
  * frequency search: log grid over [min(1e-5, 1e-3*w_small), max(1e5, 1e3*w_big)] with 2000
    points per decade, plus every pole's and zero's |Im| and wn, the grid minima refined with
    scipy.optimize.minimize_scalar (bounded, in log w, xatol 1e-12);
  * exact delay margin: sign changes of prod_i (|lambda_i(L(jw))|^2 - 1) on the grid (no
    eigenvalue tracking needed), refined with brentq; tau = ((arg lambda - pi) mod 2pi)/w;
  * transmission zeros: generalized eigenvalues (QZ) of the Rosenbrock pencil, infinite ones
    discarded by |beta| / |alpha| and checked by the rank drop of the Rosenbrock matrix; when
    C B is invertible (D = 0) also the eigenvalues of (I - B (CB)^-1 C) A on ker C.

Usage: /work/venv/bin/python tests/reference/reference.py [model.toml ...]
"""
from __future__ import annotations

import json
import math
import os
import sys
import time
import tomllib

import numpy as np
import scipy
import scipy.linalg as sla
import scipy.optimize as so

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
OUT_DIR = os.path.join(ROOT, "tests", "reference")

PAPER_GAINS = {"k22": 0.05, "kcf": -1.5, "k11": -0.05, "p": 0.6}
PAPER_RHO = 70.0
PAPER_LTR_Q = 1000.0
PTS_PER_DECADE = 2000


# ----------------------------------------------------------------------------- model files
def load_model(path):
    with open(path, "rb") as f:
        t = tomllib.load(f)
    A = np.array(t["A"], dtype=float)
    B = np.array(t["B"], dtype=float)
    C = np.array(t["C"], dtype=float)
    n = A.shape[0]
    m = B.shape[1]
    p = C.shape[0]
    D = np.array(t["D"], dtype=float) if "D" in t else np.zeros((p, m))
    assert A.shape == (n, n) and B.shape == (n, m) and C.shape == (p, n) and D.shape == (p, m)
    assert len(t["states"]) == n and len(t["inputs"]) == m and len(t["outputs"]) == p
    outs = list(t["outputs"])
    fb = [outs.index(s) for s in t["feedback"]]
    fo = [outs.index(s) for s in t["followed"]]
    return {
        "path": path, "stem": os.path.splitext(os.path.basename(path))[0],
        "name": t.get("name", ""), "description": t.get("description", ""),
        "A": A, "B": B, "C": C, "D": D, "n": n,
        "Cfb": C[fb], "Dfb": D[fb], "Cf": C[fo], "Df": D[fo],
        "feedback": list(t["feedback"]), "followed": list(t["followed"]),
    }


# ----------------------------------------------------------------------------- small helpers
def sort_by_abs(z):
    z = np.asarray(z, dtype=complex).ravel()
    # tiny imaginary parts of real eigenvalues are rounding: snap them so pairs sort stably
    z = np.where(np.abs(z.imag) <= 1e-13 * np.maximum(1.0, np.abs(z)), z.real + 0j, z)
    return sorted(z, key=lambda c: (round(abs(c), 12), c.real, c.imag))


def clist(z):
    return [[float(c.real), float(c.imag)] for c in sort_by_abs(z)]


def fnum(x):
    """float or None (JSON has no inf/nan)"""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def classical_K(g):
    k11, k22, kcf = g["k11"], g["k22"], g["kcf"]
    return np.array([[k11, 0.0], [kcf * k11, k22]])


def is_stable(poles):
    return bool(np.all(np.real(poles) < 0.0))


def mode_freqs(z):
    """|Im| and wn of a list of poles/zeros (nonzero ones)"""
    z = np.asarray(z, dtype=complex).ravel()
    z = z[np.isfinite(z)]
    out = np.concatenate([np.abs(z.imag), np.abs(z)])
    return out[out > 0]


# ----------------------------------------------------------------------------- zeros
def transmission_zeros(A, B, C, D):
    """Finite transmission zeros of the square system (A, B, C, D)."""
    n = A.shape[0]
    m = B.shape[1]
    M = np.block([[A, B], [C, D]])
    N = np.block([[np.eye(n), np.zeros((n, m))], [np.zeros((m, n)), np.zeros((m, m))]])
    # equilibrate rows/columns of the pencil by powers of 2 (exact) so that tiny C entries
    # (the paper's C is ~1e-2) do not distort the infinite/finite split
    scale_out = 2.0 ** np.round(np.log2(np.maximum(np.abs(C).max(axis=1), 1e-300)))
    scale_in = 2.0 ** np.round(np.log2(np.maximum(np.abs(B).max(axis=0), 1e-300)))
    Sr = np.concatenate([np.ones(n), 1.0 / scale_out])
    Sc = np.concatenate([np.ones(n), 1.0 / scale_in])
    Ms = (Sr[:, None] * M) * Sc[None, :]
    Ns = (Sr[:, None] * N) * Sc[None, :]
    w, _ = sla.eig(Ms, Ns, homogeneous_eigvals=True)
    alpha, beta = w[0], w[1]
    normA = max(1.0, np.abs(A).max())
    finite = np.abs(beta) > 1e-9 * np.abs(alpha) / normA
    z = alpha[finite] / beta[finite]
    # Rosenbrock rank-drop check: each zero must make [[zI-A, -B],[C, D]] singular
    good = []
    for zz in z:
        R = np.block([[zz * np.eye(n) - A, -B], [C, D]])
        R = (Sr[:, None] * R) * Sc[None, :]
        s = np.linalg.svd(R, compute_uv=False)
        if s[-1] <= 1e-7 * s[0]:
            good.append(zz)
    z = np.array(good, dtype=complex)
    # CB invertible and D = 0: n - m zeros = eig of (I - B (CB)^-1 C) A on ker C
    if not np.any(D) and np.linalg.cond(C @ B) < 1e12:
        CB = C @ B
        P = np.eye(n) - B @ np.linalg.solve(CB, C)
        Nk = sla.null_space(C)
        z2 = np.linalg.eigvals(Nk.T @ P @ A @ Nk)
        if len(z2) != len(z) or not _same_set(z, z2, 1e-6):
            raise AssertionError(f"zero methods disagree: {sort_by_abs(z)} vs {sort_by_abs(z2)}")
        z = z2  # the projection is the better-conditioned of the two
    return z


def zeros_by_polynomial(A, B, C, D, dps=60):
    """Witness for small models: psi(s) = det [[sI-A, -B], [C, D]] (= det(sI-A) det G(s)) is a
    polynomial of degree <= n; its coefficients from n+1 samples on the unit circle (exact inverse
    DFT) in 60-digit mpmath, its roots by mpmath.polyroots."""
    import mpmath as mp
    mp.mp.dps = dps
    n, m = B.shape
    N = n + 1
    Am, Bm, Cm, Dm = (mp.matrix(X.tolist()) for X in (A, B, C, D))
    vals = []
    for k in range(N):
        sk = mp.exp(2j * mp.pi * k / N)
        Rm = mp.matrix(n + m, n + m)
        for i in range(n):
            for j in range(n):
                Rm[i, j] = (sk if i == j else 0) - Am[i, j]
            for j in range(m):
                Rm[i, n + j] = -Bm[i, j]
        for i in range(m):
            for j in range(n):
                Rm[n + i, j] = Cm[i, j]
            for j in range(m):
                Rm[n + i, n + j] = Dm[i, j]
        vals.append(mp.det(Rm))
    coef = [sum(vals[k] * mp.exp(-2j * mp.pi * k * p / N) for k in range(N)) / N for p in range(N)]
    big = max(abs(c) for c in coef)
    while coef and abs(coef[-1]) < mp.mpf(10) ** (-(dps - 15)) * big:
        coef.pop()
    if len(coef) <= 1:
        return np.array([], dtype=complex)
    r = mp.polyroots([c.real for c in reversed(coef)], maxsteps=400, extraprec=4 * dps)
    return np.array([complex(x) for x in r])


def _same_set(a, b, rtol):
    a = list(sort_by_abs(a))
    b = list(sort_by_abs(b))
    if len(a) != len(b):
        return False
    used = [False] * len(b)
    for x in a:
        best = None
        for j, y in enumerate(b):
            if not used[j] and abs(x - y) <= rtol * max(1.0, abs(x)):
                best = j
                break
        if best is None:
            return False
        used[best] = True
    return True


# ----------------------------------------------------------------------------- designs
def model_following_design(mod, rho, ltr_q, model_wn=None, model_zeta=None):
    """Paper's Eq. 9-15 model-following LQR and the LTR Kalman filter.
    Returns dict (or raises DesignError)."""
    A, B, n = mod["A"], mod["B"], mod["n"]
    H = mod["Cf"]
    Cy, Dy = mod["Cfb"], mod["Dfb"]
    wn = math.hypot(0.89, 0.91) if model_wn is None else model_wn
    zeta = 0.89 / wn if model_zeta is None else model_zeta
    a11 = -0.36
    a12 = (-3.5) / (-3.3)
    a22 = -2 * zeta * wn - a11
    a21 = (a11 * a22 - wn ** 2) / a12
    Am = np.array([[a11, a12], [a21, a22]])
    Bm = np.array([[0.0], [-3.3]])
    HB = H @ B
    if np.linalg.matrix_rank(HB) < 2 or np.linalg.cond(HB) > 1e12:
        raise DesignError(f"H·B singular (rank {np.linalg.matrix_rank(HB)}, cond {np.linalg.cond(HB):.3g}); the model-following formulation needs H·B invertible")
    Az = np.block([[A, np.zeros((n, 1))], [np.zeros((1, n)), np.array([[-100.0]])]])
    Bz = np.vstack([B, np.zeros((1, 2))])
    M = np.hstack([H @ A - Am @ H, -Bm])
    Qz = M.T @ M
    Nz = M.T @ HB
    R = HB.T @ HB + rho * np.eye(2)
    # stabilizability of (Az, Bz): PBH on the closed right half plane
    for lam in np.linalg.eigvals(Az):
        if lam.real >= -1e-12:
            r = np.linalg.matrix_rank(np.hstack([lam * np.eye(n + 1) - Az, Bz]), tol=1e-9 * max(1, np.abs(Az).max()))
            if r < n + 1:
                raise DesignError(f"(A, B) not stabilizable: mode {lam:.6g} uncontrollable")
    X = sla.solve_continuous_are(Az, Bz, Qz, R, s=Nz)
    K = np.linalg.solve(R, Bz.T @ X + Nz.T)
    sf_poles = np.linalg.eigvals(Az - Bz @ K)
    if not is_stable(sf_poles):
        raise DesignError("LQR solution not stabilizing")
    res = Az.T @ X + X @ Az - (X @ Bz + Nz) @ np.linalg.solve(R, (X @ Bz + Nz).T) + Qz
    out = {"K": K, "Kx": K[:, :n], "sf_poles": sf_poles, "care_residual": float(np.abs(res).max() / max(1.0, np.abs(X).max()))}
    # Kalman filter on y_fb: W = I + q^2 B B^T, V = I
    for lam in np.linalg.eigvals(A):
        if lam.real >= -1e-12:
            r = np.linalg.matrix_rank(np.vstack([lam * np.eye(n) - A, Cy]), tol=1e-9 * max(1, np.abs(A).max()))
            if r < n:
                out["kalman_error"] = (f"(A, C_fb) not detectable: mode {lam.real:.6g}{lam.imag:+.6g}j is unobservable from "
                                       f"{mod['feedback']} (PBH rank {r} < {n}); the LTR Kalman filter cannot be designed")
                return out
    W = np.eye(n) + ltr_q ** 2 * B @ B.T
    V = np.eye(2)
    P = sla.solve_continuous_are(A.T, Cy.T, W, V)
    L = P @ Cy.T  # V = I
    obs = np.linalg.eigvals(A - L @ Cy)
    if not is_stable(obs):
        out["kalman_error"] = "Kalman filter Riccati solution not stabilizing"
        return out
    Kx = out["Kx"]
    # compensator with a feedthrough D_fb in the measurement: xh' = A xh + B u + L (y - Cy xh - Dy u)
    Ak = A - B @ Kx - L @ Cy + L @ Dy @ Kx
    out.update({"L": L, "obs_poles": obs, "Ak": Ak})
    return out


class DesignError(Exception):
    pass


# ----------------------------------------------------------------------------- loops
class Loop:
    """L(s) broken at the plant input.  kinds:
       classical: L = K (Cfb (sI-A)^-1 B + Dfb)
       sf:        L = Kx (sI-A)^-1 B
       ltr:       L = Kx (sI-Ak)^-1 Lk (Cfb (sI-A)^-1 B + Dfb)
    Also carries a state-space realization (AL, BL, CL, DL) of L for the closed-loop forms."""

    def __init__(self, kind, mod, K=None, Kx=None, Lk=None, Ak=None):
        self.kind = kind
        self.mod = mod
        A, B, Cy, Dy, n = mod["A"], mod["B"], mod["Cfb"], mod["Dfb"], mod["n"]
        self.K, self.Kx, self.Lk, self.Ak = K, Kx, Lk, Ak
        if kind == "classical":
            self.real = (A, B, K @ Cy, K @ Dy)
        elif kind == "sf":
            self.real = (A, B, Kx, np.zeros((2, 2)))
        elif kind == "ltr":
            AL = np.block([[A, np.zeros((n, n))], [Lk @ Cy, Ak]])
            BL = np.vstack([B, Lk @ Dy])
            CL = np.hstack([np.zeros((2, n)), Kx])
            self.real = (AL, BL, CL, np.zeros((2, 2)))
        else:
            raise ValueError(kind)

    # closed-loop matrix of u_in -> plant -> controller -> -u (unity negative feedback of L)
    def closed_loop(self):
        AL, BL, CL, DL = self.real
        E = np.linalg.inv(np.eye(2) + DL)
        return AL - BL @ E @ CL, BL @ E, -E @ CL, E

    def closed_loop_poles(self):
        return np.linalg.eigvals(self.closed_loop()[0])

    # L(jw) from cached plant solves (batched)
    def L_from(self, w, X, Gfb, Kc=None):
        if self.kind == "classical":
            return self.K[None] @ Gfb
        if self.kind == "sf":
            return self.Kx[None] @ X
        return Kc @ Gfb

    def L_point(self, w):
        """L(jw) at one frequency by direct dense solves"""
        A, B, n = self.mod["A"], self.mod["B"], self.mod["n"]
        s = 1j * w
        X = np.linalg.solve(s * np.eye(n) - A, B)
        G = self.mod["Cfb"] @ X + self.mod["Dfb"]
        if self.kind == "classical":
            return self.K @ G
        if self.kind == "sf":
            return self.Kx @ X
        Kc = self.Kx @ np.linalg.solve(s * np.eye(n) - self.Ak, self.Lk)
        return Kc @ G

    def T_closed_form(self, w):
        """T = I - S(jw) from the closed-loop realization of S = (I+L)^-1"""
        AS, BS, CS, DS = self.closed_loop()
        N = AS.shape[0]
        S = CS @ np.linalg.solve(1j * w * np.eye(N) - AS, BS) + DS
        return np.eye(2) - S


def sigma_of_L(L):
    """sigma_min[I + L^-1] = 1/sigma_max[L (I+L)^-1] for a stack (k,2,2)"""
    L = np.asarray(L)
    I = np.eye(2)
    IL = I + L
    # T = L (I+L)^-1  <=>  T^T = (I+L)^-T L^T
    T = np.swapaxes(np.linalg.solve(np.swapaxes(IL, -1, -2), np.swapaxes(L, -1, -2)), -1, -2)
    s = np.linalg.svd(T, compute_uv=False)[..., 0]
    with np.errstate(divide="ignore"):
        return np.where(s > 0, 1.0 / s, np.inf)


def sigma_of_T(T):
    s = np.linalg.svd(T, compute_uv=False)[..., 0]
    with np.errstate(divide="ignore"):
        return np.where(s > 0, 1.0 / s, np.inf)


def eig2(L):
    """eigenvalues of a stack of 2x2 matrices (k,2,2) -> (k,2)"""
    a, b, c, d = L[..., 0, 0], L[..., 0, 1], L[..., 1, 0], L[..., 1, 1]
    tr = a + d
    det = a * d - b * c
    disc = np.sqrt(tr * tr / 4 - det + 0j)
    l1 = tr / 2 + disc
    l2 = tr / 2 - disc
    # recompute the smaller root from the product (cancellation-free)
    big = np.where(np.abs(l1) >= np.abs(l2), l1, l2)
    with np.errstate(divide="ignore", invalid="ignore"):
        small = np.where(np.abs(big) > 0, det / big, 0)
    return np.stack([big, small], axis=-1)


def tau_of_sigma(sig, w):
    sig = np.asarray(sig, dtype=float)
    w = np.asarray(w, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(sig < 2.0, 2.0 * np.arcsin(np.minimum(sig, 2.0) / 2.0) / w, np.inf)


# ----------------------------------------------------------------------------- frequency sweep
def make_grid(freqs_of_interest):
    f = np.asarray([x for x in freqs_of_interest if np.isfinite(x) and x > 0])
    lo = min(1e-5, 1e-3 * f.min()) if len(f) else 1e-5
    hi = max(1e5, 1e3 * f.max()) if len(f) else 1e5
    lo = 10.0 ** math.floor(math.log10(lo))
    hi = 10.0 ** math.ceil(math.log10(hi))
    ndec = math.log10(hi / lo)
    grid = np.logspace(math.log10(lo), math.log10(hi), int(round(ndec * PTS_PER_DECADE)) + 1)
    extra = f[(f >= lo) & (f <= hi)]
    extra = np.concatenate([extra, extra * (1 + 1e-7), extra * (1 - 1e-7)])
    w = np.unique(np.concatenate([grid, extra]))
    return w, (lo, hi)


def _solve_stack(M0, ws, RHS, chunk):
    """X[j] = (j ws[j] I - M0)^-1 RHS for every frequency, batched dense LU"""
    n = M0.shape[0]
    I = np.eye(n)
    X = np.empty((len(ws), n, RHS.shape[1]), complex)
    for i0 in range(0, len(ws), chunk):
        wc = ws[i0:i0 + chunk]
        Mz = 1j * wc[:, None, None] * I[None] - M0[None]
        try:
            X[i0:i0 + chunk] = np.linalg.solve(Mz, np.broadcast_to(RHS, (len(wc),) + RHS.shape))
        except np.linalg.LinAlgError:
            for j in range(len(wc)):
                try:
                    X[i0 + j] = np.linalg.solve(Mz[j], RHS)
                except np.linalg.LinAlgError:
                    X[i0 + j] = np.nan  # exactly at an open-loop pole on the axis
    return X


class _Modal:
    """(jwI - M)^-1 R = V diag(1/(jw - lam)) V^-1 R, used only for the grid of large models;
    checked against dense solves at sampled frequencies (the refinement is always dense)"""

    def __init__(self, M, R, Cl):
        lam, V = np.linalg.eig(M)
        self.cond = np.linalg.cond(V)
        self.lam = lam
        self.VR = np.linalg.solve(V, R.astype(complex))
        self.CV = Cl @ V

    def __call__(self, ws):
        d = 1.0 / (1j * ws[:, None] - self.lam[None, :])
        return np.einsum("ik,wk,kj->wij", self.CV, d, self.VR, optimize=True)


MODAL_ABOVE_N = 120


def plant_sweep(mod, w, mf_list):
    """The plant solve X = (jwI-A)^-1 B is shared by every loop.  Returns Gfb = Cfb X + Dfb,
    and per model-following design Kx X and the compensator Kx (jwI-Ak)^-1 Lk (stacks k x 2 x 2).
    Dense batched LU for n <= MODAL_ABOVE_N; above, a modal evaluation on the grid checked
    against dense solves at every 97th grid frequency (relative error recorded)."""
    A, B, n = mod["A"], mod["B"], mod["n"]
    Cy, Dy = mod["Cfb"], mod["Dfb"]
    k = len(w)
    chunk = max(4, int(1.5e6 // (n * n)))
    Gfb = np.empty((k, 2, 2), complex)
    sfL = [None] * len(mf_list)
    Kc = [None] * len(mf_list)
    check = {"method": "dense" if n <= MODAL_ABOVE_N else "modal", "max_rel_err_vs_dense": 0.0}
    Cstack = np.vstack([Cy] + [d["Kx"] for d in mf_list if d is not None])
    with np.errstate(all="ignore"):
        if n <= MODAL_ABOVE_N:
            X = None
            for i0 in range(0, k, 4096):
                Xi = _solve_stack(A, w[i0:i0 + 4096], B, chunk)
                Y = Cstack[None] @ Xi
                if X is None:
                    X = np.empty((k, Cstack.shape[0], 2), complex)
                X[i0:i0 + 4096] = Y
        else:
            md = _Modal(A, B, Cstack)
            X = md(w)
            check["cond_V_plant"] = float(md.cond)
            idx = np.arange(0, k, 97)
            Xd = Cstack[None] @ _solve_stack(A, w[idx], B, chunk)
            check["max_rel_err_vs_dense"] = float(np.max(np.abs(X[idx] - Xd)) / max(1e-300, np.max(np.abs(Xd))))
            ok = np.all(np.isfinite(Xd), axis=(1, 2))
            err = np.abs(X[idx][ok] - Xd[ok]).max(axis=(1, 2)) / np.abs(Xd[ok]).max(axis=(1, 2))
            check["max_rel_err_vs_dense"] = float(err.max())
        Gfb[:] = X[:, 0:2] + Dy[None]
        row = 2
        for j, d in enumerate(mf_list):
            if d is None:
                continue
            sfL[j] = X[:, row:row + 2]
            row += 2
            if "Ak" in d:
                if n <= MODAL_ABOVE_N:
                    Kc[j] = np.empty((k, 2, 2), complex)
                    for i0 in range(0, k, 4096):
                        Kc[j][i0:i0 + 4096] = d["Kx"][None] @ _solve_stack(d["Ak"], w[i0:i0 + 4096], d["L"], chunk)
                else:
                    mk = _Modal(d["Ak"], d["L"], d["Kx"])
                    Kc[j] = mk(w)
                    idx = np.arange(0, k, 97)
                    Kd = d["Kx"][None] @ _solve_stack(d["Ak"], w[idx], d["L"], chunk)
                    err = np.abs(Kc[j][idx] - Kd).max(axis=(1, 2)) / np.abs(Kd).max(axis=(1, 2))
                    check["max_rel_err_vs_dense"] = max(check["max_rel_err_vs_dense"], float(err.max()))
                    check["cond_V_compensator"] = float(mk.cond)
    if check["method"] == "modal":
        assert check["max_rel_err_vs_dense"] < 1e-7, check
    return Gfb, sfL, Kc, check


def local_minima(y):
    y = np.asarray(y)
    idx = []
    finite = np.isfinite(y)
    for i in range(len(y)):
        if not finite[i]:
            continue
        left = y[i - 1] if i > 0 and finite[i - 1] else np.inf
        right = y[i + 1] if i + 1 < len(y) and finite[i + 1] else np.inf
        if y[i] <= left and y[i] <= right and (y[i] < left or y[i] < right):
            idx.append(i)
    return idx


def refine_min(fun, w, i):
    # bracket: 1.5 steps of the regular log grid either side (NOT the neighbouring points, which
    # may be the extra points at w_pole*(1 +- 1e-7) and would pin the search)
    r = 10.0 ** (1.5 / PTS_PER_DECADE)
    lo = max(w[i] / r, w[0])
    hi = min(w[i] * r, w[-1])
    if hi <= lo:
        return w[i], fun(w[i])
    r = so.minimize_scalar(lambda lw: fun(math.exp(lw)), bounds=(math.log(lo), math.log(hi)),
                           method="bounded", options={"xatol": 1e-12, "maxiter": 500})
    wb, fb = math.exp(r.x), r.fun
    f0 = fun(w[i])
    if f0 < fb:
        wb, fb = w[i], f0
    return wb, fb


def robustness(loop, w, Lgrid, rng):
    """sigma_min, tau_max (sigma bound) and the exact common-delay margin of one loop"""
    res = {"omega_range_rad_s": [float(rng[0]), float(rng[1])], "grid_points": int(len(w))}
    ok = np.all(np.isfinite(Lgrid), axis=(1, 2))
    wv = w[ok]
    Lv = Lgrid[ok]
    sig = sigma_of_L(Lv)

    def sig_pt(x):
        return float(sigma_of_L(loop.L_point(x)[None])[0])

    def tau_pt(x):
        s = sig_pt(x)
        # sigma >= 2 is outside the set the bound is taken over: a large finite penalty keeps
        # the bounded Brent search away from it without inf arithmetic
        return 2 * math.asin(s / 2) / x if s < 2 else 10 * math.pi / x

    # --- sigma_min: refine every grid local minimum
    if np.all(np.isinf(sig)):
        res.update(sigma_min=None, sigma_min_freq_rad_s=None, sigma_min_note="L = 0 at every frequency (sigma infinite)")
    else:
        cands = local_minima(sig)
        # the best few grid minima (all of them when there are not many)
        cands = sorted(cands, key=lambda i: sig[i])[:40]
        best = (math.inf, None)
        for i in cands:
            wb, fb = refine_min(sig_pt, wv, i)
            if fb < best[0]:
                best = (fb, wb)
        # edges of the grid, and w = 0 itself (closed-loop form: finite even with open-loop
        # integrators, since the nominal closed loop is stable)
        for i in (0, len(wv) - 1):
            if sig[i] < best[0]:
                best = (float(sig[i]), float(wv[i]))
        s0 = float(sigma_of_T(loop.T_closed_form(0.0)[None])[0])
        res["sigma_at_zero"] = fnum(s0)
        if s0 < best[0] * (1 - 1e-12):
            best = (s0, 0.0)
        res["sigma_min"] = fnum(best[0])
        res["sigma_min_freq_rad_s"] = fnum(best[1])
    # explicit small-w and large-w values
    res["sigma_at_omega_lo"] = fnum(sig[0])
    res["sigma_at_omega_hi"] = fnum(sig[-1])

    # --- tau_max: min over w with sigma < 2 of 2 asin(sigma/2)/w
    tau = tau_of_sigma(sig, wv)
    if not np.any(np.isfinite(tau)):
        res.update(tau_max_s=None, tau_max_freq_rad_s=None)
    else:
        best = (math.inf, None)
        for i in sorted(local_minima(tau), key=lambda i: tau[i])[:40]:
            wb, fb = refine_min(tau_pt, wv, i)
            if fb < best[0]:
                best = (fb, wb)
        # tau still falling where sigma reaches 2 from below: the infimum is pi / w_cross
        below = sig < 2
        for i in np.nonzero(below[:-1] & ~below[1:])[0]:
            wc = so.brentq(lambda lw: sig_pt(math.exp(lw)) - 2.0, math.log(wv[i]), math.log(wv[i + 1]), xtol=1e-14)
            wc = math.exp(wc)
            if math.pi / wc < best[0]:
                best = (math.pi / wc, wc)
        if below[-1]:
            res["tau_max_note"] = "sigma < 2 at the top of the range: the bound tends to 0 (feedthrough)"
            best = (0.0, math.inf)
        res["tau_max_s"] = fnum(best[0])
        res["tau_max_freq_rad_s"] = fnum(best[1])

    # --- exact common-delay margin
    lam = eig2(Lv)
    mag = np.abs(lam)
    res["max_abs_eig_L"] = fnum(mag.max())
    h = np.prod(mag ** 2 - 1.0, axis=-1)

    def h_pt(lw):
        lm = np.linalg.eigvals(loop.L_point(math.exp(lw)))
        return float(np.prod(np.abs(lm) ** 2 - 1.0))

    crossings = []
    for i in np.nonzero(np.sign(h[:-1]) * np.sign(h[1:]) < 0)[0]:
        try:
            lw = so.brentq(h_pt, math.log(wv[i]), math.log(wv[i + 1]), xtol=1e-15, rtol=1e-15)
        except ValueError:
            continue
        wc = math.exp(lw)
        lm = np.linalg.eigvals(loop.L_point(wc))
        j = int(np.argmin(np.abs(np.abs(lm) - 1.0)))
        t = ((np.angle(lm[j]) - math.pi) % (2 * math.pi)) / wc
        crossings.append((t, wc))
    crossings.sort()
    if crossings:
        res["delay_margin_s"] = float(crossings[0][0])
        res["delay_margin_freq_rad_s"] = float(crossings[0][1])
    else:
        res["delay_margin_s"] = None
        res["delay_margin_freq_rad_s"] = None
    res["unit_circle_crossings"] = [[float(t), float(x)] for t, x in crossings[:8]]
    res["n_unit_circle_crossings"] = len(crossings)

    # --- cross-check at the binding frequencies: closed-loop form T = I - S(jw)
    chk = 0.0
    for key in ("sigma_min_freq_rad_s", "tau_max_freq_rad_s"):
        x = res.get(key)
        if x is not None and math.isfinite(x):
            s1 = sig_pt(x)
            s2 = float(sigma_of_T(loop.T_closed_form(x)[None])[0])
            chk = max(chk, abs(s1 - s2) / s2)
    res["closed_form_check_rel"] = chk
    if res["delay_margin_s"] is not None and res["tau_max_s"] is not None:
        assert res["tau_max_s"] <= res["delay_margin_s"] * (1 + 1e-9), (res["tau_max_s"], res["delay_margin_s"])
    return res


# ----------------------------------------------------------------------------- mpmath witness
def mp_sigma(loop, w, dps=40):
    import mpmath as mp
    mp.mp.dps = dps
    AL, BL, CL, DL = loop.real
    N = AL.shape[0]
    Am = mp.matrix(AL.tolist())
    Bm = mp.matrix(BL.tolist())
    Cm = mp.matrix(CL.tolist())
    Dm = mp.matrix(DL.tolist())
    M = mp.mpc(0, w) * mp.eye(N) - Am
    X = mp.inverse(M) * Bm
    L = Cm * X + Dm
    IL = mp.eye(2) + L
    T = L * mp.inverse(IL)
    TH = T.transpose_conj() * T
    a, b, d = TH[0, 0].real, TH[0, 1], TH[1, 1].real
    lmax = (a + d) / 2 + mp.sqrt(((a - d) / 2) ** 2 + abs(b) ** 2)
    return 1 / mp.sqrt(lmax)


# ----------------------------------------------------------------------------- cases
def cases_for(stem):
    P = dict(PAPER_GAINS)
    cases = [
        {"name": "classical_paper", "design": "classical", "gains": P},
        {"name": "model_following_paper", "design": "model_following", "rho": PAPER_RHO, "ltr_q": PAPER_LTR_Q},
        {"name": "classical_k11_+0.5", "design": "classical", "gains": dict(P, k11=0.5)},
        {"name": "classical_zero", "design": "classical", "gains": {"k22": 0.0, "kcf": 0.0, "k11": 0.0, "p": 0.6}},
    ]
    if stem == "elastic_transport":
        cases += [
            {"name": "classical_k22_0.12_kcf_-0.5_k11_-0.15", "design": "classical", "gains": {"k22": 0.12, "kcf": -0.5, "k11": -0.15, "p": 0.6}},
            {"name": "classical_k22_0_k11_-0.12", "design": "classical", "gains": {"k22": 0.0, "kcf": -1.5, "k11": -0.12, "p": 0.6}},
            {"name": "classical_k22_0.08", "design": "classical", "gains": dict(P, k22=0.08)},
            {"name": "model_following_rho_1", "design": "model_following", "rho": 1.0, "ltr_q": PAPER_LTR_Q},
            {"name": "model_following_ltr_q_100", "design": "model_following", "rho": PAPER_RHO, "ltr_q": 100.0},
        ]
    return cases


def analyse(mod, cases, mp_check=None):
    t0 = time.time()
    A, B, n = mod["A"], mod["B"], mod["n"]
    ol = np.linalg.eigvals(A)
    zf = transmission_zeros(A, B, mod["Cfb"], mod["Dfb"])
    zo = transmission_zeros(A, B, mod["Cf"], mod["Df"])
    out = {
        "model": mod["stem"],
        "file": os.path.relpath(mod["path"], ROOT),
        "name": mod["name"],
        "n": n,
        "open_loop_poles": clist(ol),
        "open_loop_stable": is_stable(ol),
        "zeros_feedback": clist(zf),
        "zeros_followed": clist(zo),
    }
    if n <= 8:
        err = 0.0
        for z, (C_, D_) in ((zf, (mod["Cfb"], mod["Dfb"])), (zo, (mod["Cf"], mod["Df"]))):
            zp = zeros_by_polynomial(A, B, C_, D_)
            assert _same_set(z, zp, 1e-6), (mod["stem"], sort_by_abs(z), sort_by_abs(zp))
            for a in z:
                err = max(err, min(abs(a - b) / max(1.0, abs(a)) for b in zp))
        out["zeros_polynomial_check_rel"] = err
    # designs first (for the frequency range)
    designs = []
    freqs = list(mode_freqs(ol)) + list(mode_freqs(zf)) + list(mode_freqs(zo))
    for c in cases:
        d = {"case": c}
        try:
            if c["design"] == "classical":
                K = classical_K(c["gains"])
                E = np.eye(2) + K @ mod["Dfb"]
                if np.linalg.cond(E) > 1e12:
                    raise DesignError("I + K·D_fb singular: the loop is not well posed")
                d["loop"] = Loop("classical", mod, K=K)
                d["cl"] = d["loop"].closed_loop_poles()
                freqs += list(mode_freqs(d["cl"]))
            else:
                mf = model_following_design(mod, c["rho"], c["ltr_q"])
                d["mf"] = mf
                d["sf_loop"] = Loop("sf", mod, Kx=mf["Kx"])
                freqs += list(mode_freqs(mf["sf_poles"]))
                if "kalman_error" not in mf:
                    d["loop"] = Loop("ltr", mod, Kx=mf["Kx"], Lk=mf["L"], Ak=mf["Ak"])
                    d["cl"] = d["loop"].closed_loop_poles()
                    freqs += list(mode_freqs(d["cl"])) + list(mode_freqs(mf["obs_poles"]))
        except (DesignError, np.linalg.LinAlgError, ValueError) as e:
            d["error"] = str(e)
        designs.append(d)
    w, rng = make_grid(freqs)
    mf_list = [d.get("mf") if "error" not in d else None for d in designs]
    Gfb, sfL, Kc, chk = plant_sweep(mod, w, mf_list)
    out["sweep"] = chk
    out["omega_range_rad_s"] = [rng[0], rng[1]]
    out["grid_points"] = int(len(w))
    res_cases = []
    for j, d in enumerate(designs):
        c = d["case"]
        r = {"name": c["name"], "design": c["design"]}
        if c["design"] == "classical":
            r["gains"] = c["gains"]
        else:
            r["rho"] = c["rho"]
            r["ltr_q"] = c["ltr_q"]
        if "error" in d:
            r["error"] = d["error"]
            res_cases.append(r)
            continue
        if c["design"] == "classical":
            r["closed_loop_poles"] = clist(d["cl"])
            r["stable"] = is_stable(d["cl"])
            if r["stable"]:
                r.update(robustness(d["loop"], w, d["loop"].L_from(w, None, Gfb), rng))
        else:
            mf = d["mf"]
            r["lqr_gain"] = mf["K"].tolist()
            r["care_residual_rel"] = mf["care_residual"]
            r["state_feedback_poles"] = clist(mf["sf_poles"])
            r["robustness_state_feedback"] = dict(stable=True, **robustness(d["sf_loop"], w, sfL[j], rng))
            if "kalman_error" in mf:
                r["error"] = mf["kalman_error"]
                r["stable"] = None
            else:
                r["kalman_gain"] = mf["L"].tolist()
                r["observer_poles"] = clist(mf["obs_poles"])
                r["closed_loop_poles"] = clist(d["cl"])
                r["stable"] = is_stable(d["cl"])
                # separation: the output-feedback loop's poles are sf poles (x part) and observer poles
                sep = np.concatenate([np.linalg.eigvals(A - B @ mf["Kx"]), mf["obs_poles"]])
                r["separation_check"] = bool(_same_set(d["cl"], sep, 1e-5))
                if r["stable"]:
                    rob = robustness(d["loop"], w, Kc[j] @ Gfb, rng)
                    r["robustness"] = dict(stable=True, **rob)
                    for k in ("sigma_min", "sigma_min_freq_rad_s", "tau_max_s", "tau_max_freq_rad_s",
                              "delay_margin_s", "delay_margin_freq_rad_s", "omega_range_rad_s"):
                        r[k] = rob.get(k)
        # 40-digit check of the binding frequencies for small models
        if mp_check and r.get("stable") and n <= 12:
            errs = []
            loops = [(d["loop"], r)] if c["design"] == "classical" else [(d["sf_loop"], r["robustness_state_feedback"]), (d["loop"], r["robustness"])]
            for lp, rr in loops:
                for key in ("sigma_min_freq_rad_s", "tau_max_freq_rad_s"):
                    x = rr.get(key)
                    if x is not None and math.isfinite(x):
                        s64 = float(sigma_of_L(lp.L_point(x)[None])[0])
                        smp = float(mp_sigma(lp, x))
                        errs.append(abs(s64 - smp) / smp)
            if errs:
                r["mpmath40_check_rel"] = max(errs)
        res_cases.append(r)
    out["cases"] = res_cases
    out["_runtime_s"] = round(time.time() - t0, 2)  # printed, not stored (files stay deterministic)
    return out


# ----------------------------------------------------------------------------- output
def dump(obj, path):
    """one top-level key per line, one case per line, floats as repr"""
    parts = []
    for k, v in obj.items():
        if k == "cases":
            inner = ",\n  ".join(json.dumps(c, separators=(",", ":"), allow_nan=False) for c in v)
            parts.append(f'"cases":[\n  {inner}\n]')
        else:
            parts.append(json.dumps(k) + ":" + json.dumps(v, separators=(",", ":"), allow_nan=False))
    with open(path, "w") as f:
        f.write("{\n" + ",\n".join(parts) + "\n}\n")


def tool_versions():
    import mpmath
    return {"python": sys.version.split()[0], "numpy": np.__version__, "scipy": scipy.__version__, "mpmath": mpmath.__version__}


def paper_sanity(ref):
    """REPRODUCTION.md's 'computed' column, asserted."""
    def close(a, b, tol):
        assert abs(a - b) <= tol, (a, b, tol)

    def has(lst, z, tol):
        assert any(abs(complex(*p) - z) <= tol for p in lst), (z, lst)

    for z in (-0.4734 + 1.1819j, -0.4734 - 1.1819j, -0.4435 + 6.0212j, -0.4435 - 6.0212j):
        has(ref["open_loop_poles"], z, 1e-3)
    for z in (-0.08278, -0.45642):
        has(ref["zeros_feedback"], z, 1e-4)
    for z in (-15.875, 20.089):
        has(ref["zeros_followed"], z, 1e-3)
    cases = {c["name"]: c for c in ref["cases"]}
    c = cases["classical_paper"]
    for z in (-0.7039 + 1.1082j, -0.7538 + 6.0176j):
        has(c["closed_loop_poles"], z, 1e-3)
    close(c["sigma_min"], 1.46376, 1e-4)
    close(c["sigma_min_freq_rad_s"], 6.0132, 1e-3)
    close(c["tau_max_s"], 0.27143, 1e-4)
    close(c["tau_max_freq_rad_s"], 6.0867, 1e-3)
    assert c["delay_margin_s"] is None
    close(c["max_abs_eig_L"], 0.70, 0.01)
    m = cases["model_following_paper"]
    for z in (-0.5649 + 1.1435j, -0.7275 + 5.7994j, -100):
        has(m["state_feedback_poles"], z, 1e-3)
    sf = m["robustness_state_feedback"]
    close(sf["tau_max_s"], 0.34860, 1e-4)
    close(sf["sigma_min"], 1.70114, 1e-4)
    close(sf["sigma_min_freq_rad_s"], 5.8066, 1e-3)
    assert sf["delay_margin_s"] is None
    close(sf["max_abs_eig_L"], 0.78, 0.01)
    close(m["robustness"]["tau_max_s"], 0.34860, 1e-3)
    for z, tol in ((-0.0828, 1e-4), (-0.4564, 1e-4), (-4131, 1.0), (-21439, 1.0)):
        has(m["observer_poles"], z, tol)
    c = cases["classical_k22_0.12_kcf_-0.5_k11_-0.15"]
    close(c["tau_max_s"], 0.16246, 1e-4)
    close(c["delay_margin_s"], 0.30377, 1e-4)
    close(c["delay_margin_freq_rad_s"], 6.7831, 1e-3)


def summary(out=sys.stdout):
    """markdown table of the headline numbers of every tests/reference/*.json"""
    def f(x, d=6):
        return "—" if x is None else (f"{x:.{d}g}" if isinstance(x, float) else str(x))
    rows = ["| model | n | open loop | case | closed loop | σ_min @ ω | τ_max (σ bound) @ ω | exact delay margin @ ω |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    files = sorted(x for x in os.listdir(OUT_DIR) if x.endswith(".json"))
    def order(x):
        fam = x.startswith("elastic_transport")
        n = int(x[len("elastic_transport_"):-5]) if fam and x != "elastic_transport.json" else 0
        return (not fam, n, x)
    files.sort(key=order)
    for fn in files:
        with open(os.path.join(OUT_DIR, fn)) as fh:
            d = json.load(fh)
        first = True
        for c in d["cases"]:
            loops = [("", c)]
            if c["design"] == "model_following":
                loops = [(" (state fb)", c.get("robustness_state_feedback") or {})] + [(" (LTR)", c.get("robustness") or {})]
            for tag, r in loops:
                st = c.get("stable") if tag != " (state fb)" else True
                stxt = "error" if (st is None and "error" in c) else ("stable" if st else "unstable")
                if "error" in c and tag != " (state fb)":
                    stxt = "error: " + c["error"].split(":")[0]
                if st and r.get("sigma_min", None) is not None or (st and r.get("sigma_min_note")):
                    sm = f"{f(r.get('sigma_min'))} @ {f(r.get('sigma_min_freq_rad_s'), 5)}"
                    tm = f"{f(r.get('tau_max_s'))} @ {f(r.get('tau_max_freq_rad_s'), 5)}"
                    dm = "unbounded" if r.get("delay_margin_s") is None else f"{f(r.get('delay_margin_s'))} @ {f(r.get('delay_margin_freq_rad_s'), 5)}"
                    if r.get("sigma_min") is None:
                        sm, tm, dm = "∞ (L = 0)", "unbounded", "unbounded"
                else:
                    sm = tm = dm = ""
                rows.append(f"| {d['model'] if first else ''} | {d['n'] if first else ''} | "
                            f"{('stable' if d['open_loop_stable'] else 'unstable') if first else ''} | {c['name']}{tag} | {stxt} | {sm} | {tm} | {dm} |")
                first = False
    out.write("\n".join(rows) + "\n")


def main(argv):
    if argv and argv[0] == "--summary":
        summary()
        return
    t0 = time.time()
    if argv:
        paths = argv
    else:
        paths = [os.path.join(ROOT, "assets", "models", "elastic_transport.toml")]
        tm = os.path.join(ROOT, "tests", "models")
        paths += sorted(os.path.join(tm, f) for f in os.listdir(tm) if f.endswith(".toml"))
        paths.append(os.path.join(ROOT, "bench", "models", "elastic_transport_300.toml"))
    for p in paths:
        mod = load_model(p)
        ref = analyse(mod, cases_for(mod["stem"]), mp_check=True)
        ref["tool_versions"] = tool_versions()
        if mod["stem"] == "elastic_transport":
            paper_sanity(ref)
            ref["paper_sanity"] = "REPRODUCTION.md computed column reproduced (asserted in reference.py: paper_sanity)"
        # keep delay-sim verdicts written by delay_sim.py
        outp = os.path.join(OUT_DIR, mod["stem"] + ".json")
        if os.path.exists(outp):
            with open(outp) as f:
                old = json.load(f)
            for c_old in old.get("cases", []):
                if "delay_sim" in c_old:
                    for c in ref["cases"]:
                        # kept only while the margins they test are unchanged; else rerun delay_sim.py
                        if (c["name"] == c_old["name"] and c.get("delay_margin_s") == c_old.get("delay_margin_s")
                                and c.get("tau_max_s") == c_old.get("tau_max_s")):
                            c["delay_sim"] = c_old["delay_sim"]
                            c["delay_sim_detail"] = c_old["delay_sim_detail"]
        rt = ref.pop("_runtime_s")
        dump(ref, outp)
        print(f"{mod['stem']:28s} n={mod['n']:4d} {rt:7.1f}s  " + "  ".join(
            f"{c['name']}:{'ERR' if 'error' in c and c.get('stable') is None else ('S' if c.get('stable') else 'U')}"
            for c in ref["cases"]), flush=True)
    print(f"total {time.time() - t0:.1f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
