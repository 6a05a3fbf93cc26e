"""Speed of the answer checker on the 15 coefficients of problem set 3.

    python benchmarks/checker.py [--repeat 5] [--json] [--names m311 s331 …]

Each of the paper's 15 printed coefficients (section 3 of the paper, as problem set 3 asks for
them) is checked four ways: the printed form (a right answer, as a student types it), the
same expanded (a right answer that is not the reference's form), its negative (a sign error)
and the printed form with ``sin`` and ``cos`` exchanged (a wrong answer that needs a
diagnosis).  The reference measured in the same run is the naive check
``sympy.simplify(expanded - reference) == 0``.  The references are computed beforehand
(that is lelib's cost, not the checker's); sympy's own cache is cleared before every timed
call.  The script prints figures and ratios; it asserts nothing.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np
import sympy as sp


def printed():
    q1, q2, q3 = sp.symbols("q1 q2 q3", real=True)
    m1, m2, m3, R1, l2, l3, a2, g = sp.symbols("m1 m2 m3 R1 l2 l3 a2 g", positive=True)
    S, C = sp.sin, sp.cos
    return {
        "m111": m1 * R1 ** 2, "m211": m2 * (l2 ** 2 / 3 + a2 ** 2 / 12 + q2 ** 2),
        "m311": m3 * (l2 + q2 + l3 * C(q3)) ** 2, "m222": m2, "m322": m3, "m323": -m3 * l3 * S(q3),
        "m333": m3 * l3 ** 2, "s221": -m2 * q2, "s321": -m3 * (q2 + l2 + l3 * C(q3)),
        "s323": -m3 * l3 * C(q3), "s331": m3 * l3 * (q2 + l2 + l3 * C(q3)) * S(q3),
        "k211": m2 * q2, "k311": m3 * (l2 + q2 + l3 * C(q3)),
        "k312": -m3 * l3 * (l2 + q2 + l3 * C(q3)) * S(q3), "QG3": -m3 * g * l3 * C(q3),
    }


def _swap(e):
    return e.replace(lambda x: isinstance(x, (sp.sin, sp.cos)),
                     lambda x: (sp.cos if isinstance(x, sp.sin) else sp.sin)(x.args[0]))


def _median(fn, repeat):
    from sympy.core.cache import clear_cache
    times = []
    for _ in range(repeat):
        clear_cache()                  # sympy memoises; a repeat must not reuse the last one's work
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", action="store_true", help="print JSON instead of the table")
    ap.add_argument("--names", nargs="*", help="only these coefficients (default: all 15)")
    args = ap.parse_args(argv)
    from lelib.teach import exercises
    from lelib.teach.checker import check

    rows = []
    for name, right in printed().items():
        if args.names and name not in args.names:
            continue
        ref = exercises.reference(name)
        check(name, right)                                 # warm: imports, lambdify caches
        t_ok = _median(lambda: check(name, right), args.repeat)
        t_sign = _median(lambda: check(name, -right), args.repeat)
        t_swap = _median(lambda: check(name, _swap(right)), args.repeat)
        t_exp = _median(lambda: check(name, sp.expand(right)), args.repeat)
        t_ref = _median(lambda: sp.simplify(sp.expand(right) - ref) == 0, args.repeat)
        rows.append({"name": name, "right_s": t_ok, "expanded_s": t_exp, "sign_s": t_sign,
                     "swapped_s": t_swap, "simplify_s": t_ref,
                     "ratio_expanded_vs_simplify": t_exp / t_ref})
    if args.json:
        print(json.dumps(rows, indent=1))
        return
    keys = ("right_s", "expanded_s", "sign_s", "swapped_s", "simplify_s")
    print(f"ms per check, median of {args.repeat}; ratio = check(expanded) / simplify(expanded − reference)")
    print(f"{'':6}" + "".join(f"{h:>10}" for h in ("printed", "expanded", "−printed", "sin↔cos",
                                                   "simplify")) + f"{'ratio':>8}")
    for r in rows:
        print(f"{r['name']:6}" + "".join(f"{1e3 * r[k]:10.1f}" for k in keys)
              + f"{r['ratio_expanded_vs_simplify']:8.2f}")
    col = lambda k: 1e3 * np.array([r[k] for r in rows])
    print(f"{'median':6}" + "".join(f"{np.median(col(k)):10.1f}" for k in keys))
    print(f"{'max':6}" + "".join(f"{col(k).max():10.1f}" for k in keys))


if __name__ == "__main__":
    main()
