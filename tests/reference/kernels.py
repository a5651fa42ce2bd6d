#!/usr/bin/env python3
"""Independent numpy/scipy references for the dense kernels of src/core/lti (tests/kernels.rs).

    /work/venv/bin/python tests/reference/kernels.py > tests/reference/kernels.json

Matrices come from the same xorshift64 generator as tests/kernels.rs (bit-identical doubles),
so only the results are stored:

* `care`: random stabilizable LQR problems with cross term (A with a few unstable modes, B generic,
  joint weight [Q N; N' R] = L L'/(n+m) + 0.1 I > 0) at n = 5, 24, 96, 301;
  scipy.linalg.solve_continuous_are(A, B, Q, R, s=N): gain K = R^-1 (B'X + N'), |X|_F, X[0,0];
* `lyapunov`: F = A - (max Re eig(A) + 0.5) I (Hurwitz), S = L L' + I;
  scipy.linalg.solve_continuous_lyapunov(F', -S) for F'X + XF + S = 0: |X|_F, trace X, X[n-1,0];
* `eig`: numpy.linalg.eigvals of the random A at n = 4, 24, 96, 300;
* `zeros_cb_rank1`: tests/models/cb_rank1.toml's [q, q'] channel (C_y B of rank 1) under the
  state similarity x = T z with T = I + 0.3 G (G from the generator): zeros are invariant, so
  they must equal the model's; computed by reference.py's transmission_zeros (scipy.linalg.eig
  of the equilibrated Rosenbrock pencil, infinite eigenvalues removed, each zero checked by the
  rank drop of the Rosenbrock matrix) and cross-checked by the sign change of det of the
  Rosenbrock matrix along the real axis;
* `zeros_siso`: the four SISO channels [q, q'] x [elevator, canard] of
  tests/models/elastic_transport_{24,96}.toml, by the same method (for CB != 0 it also
  checks the pencil against the projection eig((I - B(CB)^-1 C) A) on ker C).
"""
import json
import sys
import tomllib

import os

import numpy as np
import scipy
import scipy.linalg as sl

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from reference import transmission_zeros  # noqa: E402  (the pencil method of reference.py)

MASK = (1 << 64) - 1


class Rng:
    def __init__(self, seed):
        self.s = seed & MASK

    def next(self):
        s = self.s
        s ^= (s << 13) & MASK
        s ^= s >> 7
        s ^= (s << 17) & MASK
        self.s = s
        return (s >> 11) / float(1 << 53) * 2.0 - 1.0

    def mat(self, r, c):
        # column-major fill, as nalgebra's DMatrix::from_fn visits (i fastest)
        m = np.zeros((r, c))
        for j in range(c):
            for i in range(r):
                m[i, j] = self.next()
        return m


def care_problem(n, m):
    rng = Rng(0x5DEECE66D ^ (n * 7919 + m))
    a = rng.mat(n, n) * (1.5 / np.sqrt(n)) - 0.8 * np.eye(n)
    b = rng.mat(n, m)
    l = rng.mat(n + m, n + m)
    joint = l @ l.T / (n + m) + 0.1 * np.eye(n + m)
    return rng, a, b, joint[:n, :n], joint[n:, n:], joint[:n, n:]


def cplx(v):
    return [[float(z.real), float(z.imag)] for z in v]


def sort_zeros(z):
    return sorted(z, key=lambda x: (abs(x), -x.imag))


def pencil_zeros(a, b, c, d):
    n, m, p = a.shape[0], b.shape[1], c.shape[0]
    M = np.block([[a, b], [c, d]])
    N = np.block([[np.eye(n), np.zeros((n, m))], [np.zeros((p, n + m))]])
    w = sl.eig(M, N, right=False, homogeneous_eigvals=True)
    al, be = w[0], w[1]
    keep = np.abs(be) > 1e-10 * np.abs(al)
    return sort_zeros(list(al[keep] / be[keep]))


def rosenbrock_det_sign_changes(a, b, c, d, lo, hi, k=20001):
    n = a.shape[0]
    xs = np.linspace(lo, hi, k)
    vals = []
    for x in xs:
        R = np.block([[x * np.eye(n) - a, -b], [c, d]])
        vals.append(np.linalg.slogdet(R)[0])
    return [float(0.5 * (xs[i] + xs[i + 1])) for i in range(k - 1) if vals[i] * vals[i + 1] < 0]


def load(path):
    with open(path, "rb") as f:
        t = tomllib.load(f)
    a, b, c = np.array(t["A"]), np.array(t["B"]), np.array(t["C"])
    out = t["outputs"]
    fb = [out.index(x) for x in t["feedback"]]
    return a, b, c[fb]


def main():
    res = {
        "source": "tests/reference/kernels.py",
        "versions": {"numpy": np.__version__, "scipy": scipy.__version__},
        "care": [],
        "lyapunov": [],
        "eig": [],
    }
    for n, m in ((5, 2), (24, 2), (96, 3), (301, 4)):
        rng, a, b, q, r, nn = care_problem(n, m)
        x = sl.solve_continuous_are(a, b, q, r, s=nn)
        k = np.linalg.solve(r, b.T @ x + nn.T)
        res["care"].append({
            "n": n, "m": m,
            "gain": k.tolist(),
            "x_fro": float(np.linalg.norm(x)),
            "x00": float(x[0, 0]),
        })
        ev = np.linalg.eigvals(a)
        f = a - (ev.real.max() + 0.5) * np.eye(n)
        l = rng.mat(n, n)
        s = l @ l.T + np.eye(n)
        xl = sl.solve_continuous_lyapunov(f.T, -s)
        res["lyapunov"].append({
            "n": n,
            "x_fro": float(np.linalg.norm(xl)),
            "trace": float(np.trace(xl)),
            "x_last_first": float(xl[n - 1, 0]),
        })
    for n in (4, 24, 96, 300):
        rng = Rng(0x9E3779B97F4A7C15 ^ n)
        a = rng.mat(n, n) * (2.0 / np.sqrt(n))
        res["eig"].append({"n": n, "values": cplx(sort_zeros(list(np.linalg.eigvals(a))))})

    a, b, cy = load("tests/models/cb_rank1.toml")
    n = a.shape[0]
    g = Rng(0xC0FFEE).mat(n, n)
    t = np.eye(n) + 0.3 * g
    ti = np.linalg.inv(t)
    at, bt, ct = ti @ a @ t, ti @ b, cy @ t
    d = np.zeros((2, 2))
    z = sort_zeros(list(transmission_zeros(at, bt, ct, d)))
    res["zeros_cb_rank1"] = {
        "cb_rank": int(np.linalg.matrix_rank(cy @ b)),
        "zeros": cplx(z),
        "det_sign_changes": rosenbrock_det_sign_changes(at, bt, ct, d, -1.0, 0.0),
    }
    res["zeros_siso"] = []
    for name in ("elastic_transport_24", "elastic_transport_96"):
        a, b, cy = load(f"tests/models/{name}.toml")
        for i in range(2):
            for j in range(2):
                z = sort_zeros(list(transmission_zeros(a, b[:, [j]], cy[[i], :], np.zeros((1, 1)))))
                res["zeros_siso"].append({"model": name, "output": i, "input": j, "zeros": cplx(z)})
    json.dump(res, sys.stdout, indent=None, separators=(",", ":"))
    print()


if __name__ == "__main__":
    main()
