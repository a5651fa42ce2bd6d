"""Compares two `aeroservo report --json` outputs number by number.

Usage: python bench/compare_json.py BEFORE.json AFTER.json [TOL]
Passes when both have the same keys, lists of the same lengths, equal strings and booleans,
and every pair of numbers within |a - b| <= TOL * max(|a|, |b|) (TOL default 1e-12; a null
on one side must be a null on the other). Prints the largest relative difference found.
"""
import json
import sys


def walk(a, b, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            out["errors"].append(f"{path}: keys differ: {sorted(set(a) ^ set(b))}")
        for k in set(a) & set(b):
            walk(a[k], b[k], f"{path}/{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out["errors"].append(f"{path}: length {len(a)} vs {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            walk(x, y, f"{path}/{i}", out)
    elif isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or a is None or b is None:
        if a != b:
            out["errors"].append(f"{path}: {a!r} vs {b!r}")
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)):
        scale = max(abs(a), abs(b))
        d = abs(a - b)
        rel = d / scale if scale > 0 else 0.0
        if rel > out["max_rel"]:
            out["max_rel"], out["where"] = rel, path
        if d > out["tol"] * scale:
            out["errors"].append(f"{path}: {a!r} vs {b!r} (rel {rel:.3e})")
    else:
        out["errors"].append(f"{path}: types {type(a).__name__} vs {type(b).__name__}")


def main():
    before, after = (json.load(open(p)) for p in sys.argv[1:3])
    tol = float(sys.argv[3]) if len(sys.argv) > 3 else 1e-12
    out = {"errors": [], "max_rel": 0.0, "where": "", "tol": tol}
    walk(before, after, "", out)
    for e in out["errors"][:20]:
        print("  " + e)
    status = "DIFFERENT" if out["errors"] else "same"
    print(f"{status}: max rel. difference {out['max_rel']:.3e} {out['where']} ({sys.argv[2]})")
    sys.exit(1 if out["errors"] else 0)


main()
