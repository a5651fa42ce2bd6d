#!/usr/bin/env python3
"""Third witness for the delay margins: time simulation with a true pure delay.

The loop (plant + control law) is simulated with the SAME delay tau on both plant inputs,
u_applied(t) = u(t - tau).  Method:

  * closed loop written as  X' = F X + G u_d,  u = H X + J u_d,  u_d(t) = u(t - tau)
    (classical: X = x, H = -K C_fb, J = -K D_fb; LTR: X = [x, x_hat], the compensator's
    observer driven by y = C x + D u_d);
  * step dt = tau / d (d = 200 by default, so tau is an exact multiple of dt); between samples
    u_d is the straight line through the delayed samples u_{k-d}, u_{k-d+1} (both known because
    d >= 1), and the plant is discretized EXACTLY for that input by one matrix exponential
    (scipy.linalg.expm of the block matrix [[F dt, G dt, 0], [0, 0, I], [0, 0, 0]]), so the
    only approximation is the linear interpolation of u over one step (error O(dt^2));
  * a delay line (ring buffer) of d past controls; initial state: a small fixed random vector,
    zero control history;
  * verdict from the envelope: log of the max-norm of X over consecutive windows, least-squares
    slope over the second half of the horizon: 'unstable' if it grows, 'stable' if it decays.
    The horizon is long enough for 12 e-folds of the slowest critical growth or decay (estimated
    from the eigenvalues of the discretized delay system, which are recorded as a cross-check,
    `rate_eig_1_s`), at least 60 periods of the crossing frequency, capped at 3e6 steps.

Writes the verdicts into tests/reference/<model>.json (case field `delay_sim`:
{"<tau_s>": "stable" | "unstable"}, and `delay_sim_detail`).

Usage: /work/venv/bin/python tests/reference/delay_sim.py
"""
from __future__ import annotations

import json
import math
import os
import sys
import time

import numpy as np
import scipy.linalg as sla

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import reference as R  # noqa: E402

ROOT = R.ROOT


def loop_system(mod, case):
    A, B, n = mod["A"], mod["B"], mod["n"]
    Cy, Dy = mod["Cfb"], mod["Dfb"]
    if case["design"] == "classical":
        K = R.classical_K(case["gains"])
        return A, B, -K @ Cy, -K @ Dy
    mf = R.model_following_design(mod, case["rho"], case["ltr_q"])
    L, Ak, Kx = mf["L"], mf["Ak"], mf["Kx"]
    F = np.block([[A, np.zeros((n, n))], [L @ Cy, Ak]])
    G = np.vstack([B, L @ Dy])
    H = np.hstack([np.zeros((2, n)), -Kx])
    return F, G, H, np.zeros((2, 2))


def discretize(F, G, dt):
    N, m = G.shape
    M = np.zeros((N + 2 * m, N + 2 * m))
    M[:N, :N] = F * dt
    M[:N, N:N + m] = G * dt
    M[N:N + m, N + m:] = np.eye(m)
    E = sla.expm(M)
    Phi = E[:N, :N]
    G0 = E[:N, N:N + m]           # response to a constant u over the step
    G1 = E[:N, N + m:]            # response to the ramp (u1 - u0) s/dt
    return Phi, G0 - G1, G1       # x+ = Phi x + Ga u_{k-d} + Gb u_{k-d+1}


def discrete_rate(Phi, Ga, Gb, H, J, d, dt):
    """growth rate (1/s) of the discretized delay system from its eigenvalues:
    state [X_k, u_{k-1}, ..., u_{k-d}], u_k = H X_k + J u_{k-d}"""
    N = Phi.shape[0]
    m = H.shape[0]
    S = N + m * d
    T = np.zeros((S, S))
    # X_{k+1} = Phi X_k + Ga u_{k-d} + Gb u_{k-d+1}
    T[:N, :N] = Phi
    T[:N, N + m * (d - 1):] += Ga
    if d == 1:
        # u_{k-d+1} = u_k = H X_k + J u_{k-1}
        T[:N, :N] += Gb @ H
        T[:N, N:N + m] += Gb @ J
    else:
        T[:N, N + m * (d - 2):N + m * (d - 1)] += Gb
    # new u_{k} placed in slot 0 (u_{k} becomes u_{(k+1)-1})
    T[N:N + m, :N] = H
    T[N:N + m, N + m * (d - 1):] += J
    # shift the line
    for i in range(1, d):
        T[N + m * i:N + m * (i + 1), N + m * (i - 1):N + m * i] = np.eye(m)
    lam = np.linalg.eigvals(T)
    rho = np.abs(lam).max()
    return math.log(rho) / dt, lam


def simulate(F, G, H, J, tau, w_c, d=200, seed=7, max_steps=3_000_000):
    dt = tau / d
    Phi, Ga, Gb = discretize(F, G, dt)
    rate_eig, _ = discrete_rate(Phi, Ga, Gb, H, J, d, dt)
    # horizon: 12 e-folds of the critical rate, >= 60 periods of w_c, capped
    T_h = max(12.0 / max(abs(rate_eig), 1e-9), 60 * 2 * math.pi / w_c, 2000 * tau)
    steps = int(min(max_steps, math.ceil(T_h / dt)))
    N = Phi.shape[0]
    m = H.shape[0]
    rng = np.random.default_rng(seed)
    X = 1e-6 * rng.standard_normal(N)
    buf = np.zeros((d + 1, m))   # ring: buf[k % (d+1)] = u_k
    nwin = 200
    per = max(1, steps // nwin)
    env = []
    cur = 0.0
    Hm, Jm = H, J
    for k in range(steps):
        ud = buf[(k - d) % (d + 1)] if k >= d else np.zeros(m)
        u = Hm @ X + Jm @ ud
        buf[k % (d + 1)] = u
        ud1 = buf[(k - d + 1) % (d + 1)] if k - d + 1 >= 0 else np.zeros(m)
        X = Phi @ X + Ga @ ud + Gb @ ud1
        a = np.abs(X).max()
        if a > cur:
            cur = a
        if (k + 1) % per == 0:
            env.append(cur)
            cur = 0.0
        if not np.isfinite(a) or a > 1e200:
            break
    env = np.array(env)
    t = (np.arange(len(env)) + 0.5) * per * dt
    h = len(env) // 2
    env = np.maximum(env, 1e-300)
    slope = float(np.polyfit(t[h:], np.log(env[h:]), 1)[0]) if len(env) - h >= 3 else float("nan")
    verdict = "unstable" if slope > 0 else "stable"
    return {"tau_s": tau, "verdict": verdict, "growth_rate_sim_1_s": slope, "rate_eig_1_s": rate_eig,
            "dt_s": dt, "delay_steps": d, "steps": steps, "horizon_s": steps * dt,
            "envelope_ratio_end_over_mid": float(env[-1] / env[h])}


def witness(model_path, case_name, extra_factors=()):
    mod = R.load_model(model_path)
    jpath = os.path.join(R.OUT_DIR, mod["stem"] + ".json")
    with open(jpath) as f:
        ref = json.load(f)
    case = next(c for c in ref["cases"] if c["name"] == case_name)
    dm = case["delay_margin_s"]
    wdm = case["delay_margin_freq_rad_s"]
    tm = case["tau_max_s"]
    F, G, H, J = loop_system(mod, case)
    runs = [("sigma_bound_tau_max", tm), ("0.97*delay_margin", 0.97 * dm), ("1.03*delay_margin", 1.03 * dm)]
    runs += [(f"{x}*delay_margin", x * dm) for x in extra_factors]
    verdicts = {}
    detail = []
    for label, tau in runs:
        t0 = time.time()
        r = simulate(F, G, H, J, tau, wdm)
        r["label"] = label
        rt = round(time.time() - t0, 2)
        verdicts[repr(float(tau))] = r["verdict"]
        detail.append(r)
        print(f"  {mod['stem']}/{case_name}: tau = {tau:.6g} s ({label}): {r['verdict']}"
              f"  (sim rate {r['growth_rate_sim_1_s']:+.4g} 1/s, eig rate {r['rate_eig_1_s']:+.4g} 1/s,"
              f" {r['steps']} steps, {rt} s)", flush=True)
    expect = {"sigma_bound_tau_max": "stable", "0.97*delay_margin": "stable", "1.03*delay_margin": "unstable"}
    for r in detail:
        if r["label"] in expect:
            assert r["verdict"] == expect[r["label"]], (model_path, case_name, r)
            # the simulation and the eigenvalues of the discretized delay system agree on the sign
            assert (r["growth_rate_sim_1_s"] > 0) == (r["rate_eig_1_s"] > 0), r
    case["delay_sim"] = verdicts
    case["delay_sim_detail"] = detail
    R.dump(ref, jpath)


def main():
    t0 = time.time()
    witness(os.path.join(ROOT, "assets", "models", "elastic_transport.toml"), "classical_k22_0.12_kcf_-0.5_k11_-0.15")
    witness(os.path.join(ROOT, "tests", "models", "hf_mode_850.toml"), "classical_paper")
    witness(os.path.join(ROOT, "tests", "models", "cb_rank1.toml"), "classical_paper")
    print(f"total {time.time() - t0:.1f} s")


if __name__ == "__main__":
    main()
