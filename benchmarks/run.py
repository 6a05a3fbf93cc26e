#!/usr/bin/env python
"""lelib speed benchmarks — one entry point.

    python benchmarks/run.py [--quick | --smoke] [--json FILE] [--all]

Measures, in µs per configuration with the spread over repeats, each operation × each
implementation — lelib's direct (batched numpy) path, lelib's compiled path
(:mod:`lelib.compiled`), Pinocchio (from Python, one call per configuration, as a user
loops), roboticstoolbox-python where installed — on PUMA 560; the interactive cost of one
configuration; the paper arm's drive forces along a 500-sample trajectory; the growth of
M, S, K with the number of joints (fitted exponent); symbolic and compile times.  Every
reference is measured in the same run, interleaved with lelib (round-robin over the
implementations in each repeat) so that load from other processes hits all alike.

Prints a table and writes JSON (default ``benchmarks/results/latest.json``) with
``machine``, ``results``, ``ratios`` (``direct_vs_pinocchio``, ``compiled_vs_pinocchio``:
PUMA 560, N = 10⁴, M + S + K + Q_G against crba + computeCoriolisMatrix +
computeGeneralizedGravity), ``growth_exponent`` and ``targets``.

``--quick`` (under two minutes) uses fewer repeats; ``--smoke`` (seconds) only proves the
script works; ``--all`` also runs ``benchmarks/analysis.py``, ``benchmarks/grading.py`` and
``benchmarks/checker.py`` when present.  See benchmarks/README.md (OPENBLAS_CORETYPE note included).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import peers  # noqa: E402

MODES = {
    #          N (PUMA)  repeats  N=1 calls  growth N  growth n            traj repeats
    "smoke": dict(N=200, R=2, calls=20, gN=200, gn=range(2, 6), gR=2, tR=3, sym=False, gc=False,
                  steps=20),
    "quick": dict(N=10_000, R=7, calls=300, gN=3000, gn=(2, 3, 4, 6, 8, 10, 12, 16, 20, 25, 30),
                  gR=5, tR=15, sym=True, gc=True, steps=200),
    "full": dict(N=10_000, R=15, calls=1000, gN=10_000, gn=tuple(range(2, 13)) + (14, 16, 18, 20,
                 22, 25, 28, 30), gR=9, tR=41, sym=True, gc=True, steps=500),
}
SECTIONS = ("puma560_batch", "interactive", "trajectory", "growth", "symbolic")
TARGETS = {  # name: (limit, unit, description)
    # the batched and symbolic paths
    "direct_vs_pinocchio": (5.0, "×", "direct M+S+K+Q_G, N=10⁴, vs Pinocchio"),
    "compiled_vs_pinocchio": (1.0, "×", "compiled M+S+K+Q_G, N=10⁴, vs Pinocchio"),
    "interactive_us": (150.0, "µs", "direct M, S, K, Q_G at one configuration"),
    "trajectory_ms": (20.0, "ms", "paper-3dof Q_D over 500 trajectory samples"),
    "growth_exponent": (3.0, "", "cost of M, S, K per configuration ∝ n^p"),
    "paper_coefficients_s": (2.0, "s", "all paper-3dof coefficients, simplified (incl. import)"),
    "puma_symbolic_cse_s": (20.0, "s", "PUMA 560 symbolic M, S, K unsimplified + CSE"),
    "puma_compile_s": (20.0, "s", "compile PUMA 560 (M, S, K, Q_G, Q_D, per-link parts)"),
    # the calls users write, one configuration, inverse and forward dynamics
    "four_calls_vs_pinocchio": (2.0, "×", "direct M, S, K, Q_G as 4 calls, N=10⁴, vs Pinocchio"),
    "direct_qd_vs_rnea": (2.5, "×", "direct Q_D, N=10⁴, vs Pinocchio rnea"),
    "compiled_qd_vs_rnea": (0.7, "×", "compiled Q_D, N=10⁴, vs Pinocchio rnea"),
    "compiled_qd_vs_rtb": (1.0, "×", "compiled Q_D, N=10⁴, vs roboticstoolbox rne (batched)"),
    "compiled_n1_vs_pinocchio": (3.0, "×", "compiled M+S+K+Q_G at N=1 vs Pinocchio at N=1"),
    "direct_n1_vs_pinocchio": (9.0, "×", "direct M+S+K+Q_G at N=1 vs Pinocchio at N=1"),
    "rk4_step_vs_aba": (15.0, "×", "one RK4 step, compiled, N=1, vs Pinocchio aba at N=1"),
    "numeric_ms": (1.0, "ms", "Model.numeric() of paper-3dof (a new parameter value)"),
    "compiled_vs_direct_growth": (1.0, "×", "compiled / direct M+S+K+Q_G, worst n of the growth"),
    "puma_coefficients_s": (20.0, "s", "lelib coefficients puma560 (simplified, exact, per link)"),
    "ur5_coefficients_s": (20.0, "s", "lelib coefficients ur5.urdf (simplified, exact, per link)"),
}


# =======================================================================================
# measuring
# =======================================================================================
def _stats(samples, per):
    a = np.asarray(samples, float) / per * 1e6
    q1, med, q3 = np.percentile(a, [25, 50, 75])
    return {"median": float(med), "q1": float(q1), "q3": float(q3), "min": float(a.min()),
            "max": float(a.max()), "repeats": int(a.size)}


def round_robin(fns, repeats, per):
    """Time every ``fns[name]()`` ``repeats`` times, interleaved; µs per configuration."""
    for f in fns.values():                      # warm-up (caches, first-call costs)
        f()
    samples = {k: [] for k in fns}
    for _ in range(repeats):
        for k, f in fns.items():
            t = time.perf_counter()
            f()
            samples[k].append(time.perf_counter() - t)
    return {k: _stats(v, per) for k, v in samples.items()}


def fresh(model, f):
    """``f`` with the model's memo of recent batches emptied first: a call that computes
    (the memo would otherwise serve the same batch again from memory)."""
    def run():
        model.cache.pop("memo", None)
        return f()
    return run


def load_now():
    return round(os.getloadavg()[0], 2)


def machine():
    info = {"python": platform.python_version(), "platform": platform.platform(),
            "cores": os.cpu_count(), "processor": platform.processor() or platform.machine()}
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                info["cpu"] = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    for dist in ("numpy", "sympy", "pin", "roboticstoolbox-python", "lelib"):
        info[dist.replace("-", "_")] = peers.version(dist) or "not installed"
    try:
        blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        info["blas"] = f"{blas.get('name')} {blas.get('version')}"
    except Exception:  # pragma: no cover - numpy without the dict form
        info["blas"] = "unknown"
    info["OPENBLAS_CORETYPE"] = os.environ.get("OPENBLAS_CORETYPE")
    info["OPENBLAS_L2_SIZE"] = os.environ.get("OPENBLAS_L2_SIZE")
    if peers.available("threadpoolctl"):
        from threadpoolctl import threadpool_info
        info["threadpools"] = [{k: d.get(k) for k in ("internal_api", "version", "architecture",
                                                      "num_threads")} for d in threadpool_info()]
    info["load_average_start"] = list(os.getloadavg())
    return info


# =======================================================================================
# sections
# =======================================================================================
NOT_INSTALLED = "not installed"


def puma_batch(cfg, results):
    """PUMA 560, N configurations: every operation × implementation."""
    import lelib
    from lelib.compiled import compile_model
    from lelib.dynamics import dynamics_terms
    from lelib.models import load_model

    m = load_model("puma560")
    N, R = cfg["N"], cfg["R"]
    rng = np.random.default_rng(0)
    Q, Qd, Qdd = rng.uniform(-np.pi, np.pi, (3, N, 6))
    outs = ("M", "S", "K", "QG", "QD")
    cm = compile_model(m, outputs=outs)
    cn = compile_model(m, outputs=outs, backend="numpy")
    d = lambda f: fresh(m, f)                      # every direct call computes

    def four_direct():
        m.cache.pop("memo", None)
        return lelib.M(m, Q), lelib.S(m, Q), lelib.K(m, Q), lelib.Q_G(m, Q)

    ops = {
        "M": {"lelib direct": d(lambda: lelib.M(m, Q)), "lelib compiled": lambda: cm.M(Q),
              "lelib compiled (numpy)": lambda: cn.M(Q)},
        "S": {"lelib direct": d(lambda: lelib.S(m, Q)), "lelib compiled": lambda: cm.S(Q),
              "lelib compiled (numpy)": lambda: cn.S(Q)},
        "K": {"lelib direct": d(lambda: lelib.K(m, Q)), "lelib compiled": lambda: cm.K(Q),
              "lelib compiled (numpy)": lambda: cn.K(Q)},
        "Q_G": {"lelib direct": d(lambda: lelib.Q_G(m, Q)), "lelib compiled": lambda: cm.Q_G(Q),
                "lelib compiled (numpy)": lambda: cn.Q_G(Q)},
        "M, S, K, Q_G (4 calls)": {
            "lelib direct": four_direct,
            "lelib compiled": lambda: (cm.M(Q), cm.S(Q), cm.K(Q), cm.Q_G(Q))},
        "M+S+K+Q_G": {"lelib direct": d(lambda: dynamics_terms(m, Q)),
                      "lelib compiled": lambda: cm.terms(Q),
                      "lelib compiled (numpy)": lambda: cn.terms(Q)},
        "C (Christoffel)": {"lelib direct": d(lambda: lelib.C(m, Q, Qd))},
        "Q_D (inverse dynamics)": {"lelib direct": d(lambda: lelib.Q_D(m, Q, Qd, Qdd)),
                                   "lelib compiled": lambda: cm.Q_D(Q, Qd, Qdd),
                                   "lelib compiled (numpy)": lambda: cn.Q_D(Q, Qd, Qdd)},
    }
    if peers.available("pinocchio"):
        import pinocchio as pin
        pm = peers.pinocchio_model(m)
        pd = pm.createData()

        def loop(f):
            def run():
                for i in range(N):
                    f(Q[i], Qd[i], Qdd[i])
            return run

        crba = loop(lambda q, v, a: pin.crba(pm, pd, q))
        cor = loop(lambda q, v, a: pin.computeCoriolisMatrix(pm, pd, q, v))
        grav = loop(lambda q, v, a: pin.computeGeneralizedGravity(pm, pd, q))

        def three(q, v, a):
            pin.crba(pm, pd, q)
            pin.computeCoriolisMatrix(pm, pd, q, v)
            pin.computeGeneralizedGravity(pm, pd, q)

        ops["M"]["Pinocchio"] = crba
        ops["C (Christoffel)"]["Pinocchio"] = cor
        ops["Q_G"]["Pinocchio"] = grav
        ops["M+S+K+Q_G"]["Pinocchio"] = loop(three)
        ops["M, S, K, Q_G (4 calls)"]["Pinocchio"] = loop(three)
        ops["Q_D (inverse dynamics)"]["Pinocchio"] = loop(lambda q, v, a: pin.rnea(pm, pd, q, v, a))
    rtb = peers.rtb_puma560()
    if rtb is not None:
        ops["M"]["roboticstoolbox"] = lambda: rtb.inertia(Q)
        ops["C (Christoffel)"]["roboticstoolbox"] = lambda: rtb.coriolis(Q, Qd)
        ops["Q_G"]["roboticstoolbox"] = lambda: rtb.gravload(Q)
        ops["Q_D (inverse dynamics)"]["roboticstoolbox"] = lambda: rtb.rne(Q, Qd, Qdd)
    impls = ["lelib direct", "lelib compiled", "lelib compiled (numpy)", "Pinocchio",
             "roboticstoolbox"]
    for op, fns in ops.items():
        st = round_robin(fns, R, N)
        for impl in impls:
            row = {"section": "puma560 batch", "model": "puma560", "operation": op,
                   "implementation": impl, "N": N}
            if impl in st:
                row.update(status="ok", us_per_config=st[impl])
            elif impl == "Pinocchio" and not peers.available("pinocchio"):
                row.update(status=NOT_INSTALLED)
            elif impl == "roboticstoolbox" and rtb is None:
                row.update(status=NOT_INSTALLED)
            else:
                row.update(status="n/a")
            results.append(row)
    return {"compile_seconds_or_load": cm.seconds, "compiled_from_cache": cm.from_cache,
            "compiled_backend": cm.backend, "compiled_native_error": cm.native_error,
            "load": load_now()}


def interactive(cfg, results):
    """One configuration at a time (sliders, simulation steps): fixed costs per call."""
    import lelib
    from lelib.analysis.simulation import simulate
    from lelib.compiled import compile_model
    from lelib.dynamics import dynamics_terms
    from lelib.models import load_model

    m = load_model("puma560")
    calls = cfg["calls"]
    # a new configuration at every call (a slider moving): nothing is reused between calls
    Q = np.random.default_rng(1).uniform(-np.pi, np.pi, (calls, 6))
    V = np.full((calls, 6), 0.3)
    cm = compile_model(m, outputs=("M", "S", "K", "QG", "FD"))

    def rep(f):
        def run():
            for i in range(calls):
                f(Q[i], V[i])
        return run

    fns = {
        "lelib direct: dynamics_terms": rep(lambda q, v: dynamics_terms(m, q)),
        "lelib direct: M, S, K, Q_G (4 calls)": rep(
            lambda q, v: (lelib.M(m, q), lelib.S(m, q), lelib.K(m, q), lelib.Q_G(m, q))),
        "lelib compiled: terms": rep(lambda q, v: cm.terms(q)),
        "lelib compiled: M, S, K, Q_G (4 calls)": rep(
            lambda q, v: (cm.M(q), cm.S(q), cm.K(q), cm.Q_G(q))),
        "lelib compiled: forward dynamics": rep(lambda q, v: cm.forward_dynamics(q, v)),
    }
    if peers.available("pinocchio"):
        import pinocchio as pin
        pm = peers.pinocchio_model(m)
        pd = pm.createData()
        fns["Pinocchio: crba + Coriolis + gravity"] = rep(lambda q, v: (
            pin.crba(pm, pd, q), pin.computeCoriolisMatrix(pm, pd, q, v),
            pin.computeGeneralizedGravity(pm, pd, q)))
        zero = np.zeros(6)
        fns["Pinocchio: aba (forward dynamics)"] = rep(lambda q, v: pin.aba(pm, pd, q, v, zero))
    st = round_robin(fns, cfg["R"], calls)
    for k, s_ in st.items():
        impl, op = k.split(": ")
        results.append({"section": "interactive (N = 1)", "model": "puma560", "operation": op,
                        "implementation": impl, "N": 1, "status": "ok", "us_per_config": s_})
    # one RK4 step of forward dynamics: a simulation of `steps` steps at constant drive, per
    # step (the compiled model integrates in its library; the direct path steps in Python)
    steps, dt = cfg["steps"], 1e-3
    q0, tau = np.array([0.1, -0.4, 0.3, 0.2, -0.1, 0.5]), np.array([1.0, 20.0, 5.0, 0.1, 0.1, 0.01])
    sims = {"lelib compiled: RK4 step (constant drive)":
            lambda: simulate(cm, q0, np.zeros(6), steps * dt, dt, drive=tau),
            "lelib compiled: RK4 step (drive(t, q, qd))":
            lambda: simulate(cm, q0, np.zeros(6), steps * dt, dt, drive=lambda t, q, qd: tau),
            "lelib direct: RK4 step (constant drive)":
            lambda: simulate(m, q0, np.zeros(6), max(1, steps // 10) * dt, dt, drive=tau)}
    per = {"lelib direct: RK4 step (constant drive)": max(1, steps // 10)}
    sst = {}
    for k, f in sims.items():
        sst.update(round_robin({k: f}, max(3, cfg["R"] // 2), per.get(k, steps)))
    for k, s_ in sst.items():
        impl, op = k.split(": ")
        results.append({"section": "interactive (N = 1)", "model": "puma560", "operation": op,
                        "implementation": impl, "N": 1, "status": "ok", "us_per_config": s_})
    # Model.numeric() of the symbolic paper arm at a new parameter value (a slider's refresh)
    sym = load_model("paper-3dof")
    sym.numeric()
    vals = iter(np.linspace(1.0, 3.0, 100_000))
    nst = round_robin({"lelib: Model.numeric()": lambda: sym.numeric(m3=float(next(vals)))},
                      max(50, cfg["calls"]), 1)
    results.append({"section": "interactive (N = 1)", "model": "paper-3dof",
                    "operation": "Model.numeric() (a new m3)", "implementation": "lelib direct",
                    "N": 1, "status": "ok", "us_per_config": nst["lelib: Model.numeric()"]})
    # the first call on a fresh model (its float arrays are built then)
    first = []
    for i in range(max(3, cfg["R"])):
        fresh_model = load_model("puma560")
        t = time.perf_counter()
        dynamics_terms(fresh_model, Q[i])
        first.append(time.perf_counter() - t)
    fs = _stats(first, 1)
    results.append({"section": "interactive (N = 1)", "model": "puma560",
                    "operation": "first call on a fresh model", "implementation": "lelib direct",
                    "N": 1, "status": "ok", "us_per_config": fs})
    out = {"interactive_us": st["lelib direct: dynamics_terms"]["median"],
           "interactive_4calls_us": st["lelib direct: M, S, K, Q_G (4 calls)"]["median"],
           "compiled_n1_us": st["lelib compiled: terms"]["median"],
           "rk4_step_us": sst["lelib compiled: RK4 step (constant drive)"]["median"],
           "rk4_step_callable_us": sst["lelib compiled: RK4 step (drive(t, q, qd))"]["median"],
           "numeric_ms": nst["lelib: Model.numeric()"]["median"] / 1e3,
           "first_call_us": fs["median"], "load": load_now()}
    if "Pinocchio: crba + Coriolis + gravity" in st:
        out["pinocchio_n1_us"] = st["Pinocchio: crba + Coriolis + gravity"]["median"]
        out["aba_n1_us"] = st["Pinocchio: aba (forward dynamics)"]["median"]
    return out


def trajectory(cfg, results):
    """paper-3dof drive forces along the paper's straight-line motion, 500 samples."""
    import lelib
    from lelib.compiled import compile_model
    from lelib.models import load_model
    from lelib.analysis.trajectory import line_trajectory

    sym = load_model("paper-3dof")
    arm = sym.numeric()
    tr = line_trajectory(arm, (0.6, -0.2, 0.5), (0.25, 0.5, 0.75), duration=1.5, samples=500)
    cm = compile_model(sym, outputs=("QD",), params="arguments")
    fns = {"lelib direct: Q_D": fresh(arm, lambda: lelib.Q_D(arm, tr.q, tr.qd, tr.qdd)),
           "lelib direct: kinetostatics (per link)": fresh(arm, lambda: lelib.kinetostatics(
               arm, tr.q, tr.qd, tr.qdd)),
           "lelib compiled: Q_D": lambda: cm.Q_D(tr.q, tr.qd, tr.qdd)}
    st = round_robin(fns, cfg["tR"], 1)          # per call of 500 samples
    for k, s in st.items():
        impl, op = k.split(": ")
        results.append({"section": "trajectory", "model": "paper-3dof",
                        "operation": op + " (500 samples)", "implementation": impl, "N": 500,
                        "status": "ok", "us_per_call": s})
    return {"load": load_now(), "trajectory_ms": st["lelib direct: Q_D"]["median"] / 1e3,
            "trajectory_kinetostatics_ms":
                st["lelib direct: kinetostatics (per link)"]["median"] / 1e3,
            "trajectory_compiled_ms": st["lelib compiled: Q_D"]["median"] / 1e3}


def growth(cfg, results):
    """Random dense chains n = 2 … 30: per-configuration cost of M, S, K, Q_G, direct,
    compiled and Pinocchio; log-log fits."""
    from lelib.compiled import compile_model
    from lelib.compiled.model import MAX_GENERATED_JOINTS
    from lelib.dynamics import dynamics_terms

    rng = np.random.default_rng(12)
    ns, direct, pin_t, comp, comp_s, comp_n = [], [], [], [], [], []
    have_pin = peers.available("pinocchio")
    if have_pin:
        import pinocchio as pin
    for n in cfg["gn"]:
        N = cfg["gN"] if n <= 12 else max(200, cfg["gN"] // 5)
        model = peers.random_chain(rng, n)
        Q, Qd = rng.uniform(-np.pi, np.pi, (2, N, n))
        fns = {"direct": fresh(model, lambda: dynamics_terms(model, Q))}
        cm = None
        if cfg["gc"]:
            cm = compile_model(model)
            comp_s.append(cm.seconds)
            if cm.backend != "direct":           # beyond: the same engine as the direct path
                fns["compiled"] = lambda cm=cm: cm.terms(Q)
        if have_pin:
            pm = peers.pinocchio_model(model)
            pd = pm.createData()

            def three(pm=pm, pd=pd):
                for i in range(N):
                    pin.crba(pm, pd, Q[i])
                    pin.computeCoriolisMatrix(pm, pd, Q[i], Qd[i])
                    pin.computeGeneralizedGravity(pm, pd, Q[i])
            fns["Pinocchio"] = three
        st = round_robin(fns, cfg["gR"], N)
        ns.append(n)
        direct.append(st["direct"]["median"])
        results.append({"section": "growth", "model": f"random-{n}",
                        "operation": "M+S+K+Q_G", "implementation": "lelib direct", "N": N,
                        "n": n, "status": "ok", "us_per_config": st["direct"]})
        if cm is not None:
            c = st.get("compiled", st["direct"])
            comp.append(c["median"])
            comp_n.append(n)
            results.append({"section": "growth", "model": f"random-{n}",
                            "operation": "M+S+K+Q_G",
                            "implementation": f"lelib compiled", "N": N, "n": n,
                            "status": "ok" if "compiled" in st else "= direct",
                            "backend": cm.backend, "us_per_config": c})
        if have_pin:
            pin_t.append(st["Pinocchio"]["median"])
            results.append({"section": "growth", "model": f"random-{n}",
                            "operation": "crba + Coriolis + gravity", "implementation": "Pinocchio",
                            "N": N, "n": n, "status": "ok", "us_per_config": st["Pinocchio"]})

    def fit(xs, ys, lo=None):
        sel = [i for i, x in enumerate(xs) if lo is None or x >= lo]
        if len(sel) < 2:
            return None
        return float(np.polyfit(np.log(np.array(xs)[sel]), np.log(np.array(ys)[sel]), 1)[0])

    big = 12 if ns[-1] >= 20 else 6
    out = {"n": ns, "direct_us": direct, "exponent": fit(ns, direct), "large_n_from": big,
           "exponent_large_n": fit(ns, direct, big), "floor_us": float(min(direct)),
           "max_generated_joints": MAX_GENERATED_JOINTS}
    if comp:
        out["compiled_us"] = comp
        out["compiled_compile_or_load_s"] = comp_s
        ratios = [c / d_ for c, d_, n in zip(comp, direct, ns) if n <= max(MAX_GENERATED_JOINTS.values())]
        out["compiled_vs_direct_worst"] = float(max(ratios)) if ratios else None
        out["compiled_exponent"] = fit(ns, comp)
    if pin_t:
        out["pinocchio_us"] = pin_t
        out["pinocchio_exponent"] = fit(ns, pin_t)
        out["pinocchio_exponent_large_n"] = fit(ns, pin_t, big)
        out["pinocchio_floor_us"] = float(min(pin_t))
    out["load"] = load_now()
    return out


def symbolic(cfg):
    """Symbolic and code-generation times (fresh models, no cache)."""
    import sympy as sp
    import lelib
    from lelib.compiled import compile_model
    from lelib.models import load_model

    out = {}
    # all paper-3dof coefficients, simplified, in a fresh interpreter (import included)
    code = ("import time; t = time.perf_counter(); import lelib; "
            "from lelib.models import load_model; "
            "c = lelib.coefficients(load_model('paper-3dof')); "
            "print(time.perf_counter() - t, len(c))")
    runs = []
    for _ in range(3 if cfg["sym"] else 1):
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           check=True, cwd=ROOT)
        secs, count = r.stdout.split()
        runs.append(float(secs))
    out["paper_coefficients_s"] = float(np.median(runs))
    out["paper_coefficients_count"] = int(count)
    if not cfg["sym"]:
        return out
    # a real arm's every coefficient through the command line, with its progress on stderr
    for name, spec in (("puma", "puma560"), ("ur5", str(ROOT / "examples" / "models" / "ur5.urdf"))):
        if name == "ur5" and not Path(spec).exists():
            continue
        before = os.times()
        t = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "lelib", "coefficients", spec, "--json"],
                           capture_output=True, text=True, cwd=ROOT)
        wall = time.perf_counter() - t
        after = os.times()
        coeffs = json.loads(r.stdout) if r.returncode == 0 else {}
        floats = [k for k, v in coeffs.items() if any(
            isinstance(a, sp.Float) for a in sp.sympify(v).atoms(sp.Number))]
        out[f"{name}_coefficients_s"] = wall
        out[f"{name}_coefficients_cpu_s"] = ((after.children_user + after.children_system)
                                             - (before.children_user + before.children_system))
        out[f"{name}_coefficients_count"] = len(coeffs)
        out[f"{name}_coefficients_with_floats"] = len(floats)
        out[f"{name}_coefficients_progress_lines"] = len(r.stderr.strip().splitlines())
        out[f"{name}_coefficients_exit"] = r.returncode
    p = load_model("puma560")
    t = time.perf_counter()
    Ms, Ss, Ks = (lelib.M(p, simplify=False), lelib.S(p, simplify=False),
                  lelib.K(p, simplify=False))
    t1 = time.perf_counter()
    repl, red = sp.cse(list(Ms) + list(Ss) + list(Ks))
    t2 = time.perf_counter()
    out.update(puma_symbolic_build_s=t1 - t, puma_cse_s=t2 - t1, puma_symbolic_cse_s=t2 - t,
               puma_cse_subexpressions=len(repl))
    t = time.perf_counter()
    cm = compile_model(load_model("puma560"), outputs="all", cache=False)
    out["puma_compile_s"] = time.perf_counter() - t
    out["puma_compile_backend"] = cm.backend
    t = time.perf_counter()
    compile_model(load_model("puma560"), cache=False)
    out["puma_compile_totals_s"] = time.perf_counter() - t
    t = time.perf_counter()
    compile_model(load_model("puma560"), outputs="all", cache=False, backend="numpy")
    out["puma_compile_numpy_s"] = time.perf_counter() - t
    out["load"] = load_now()
    return out


def extras(quick):
    """``--all``: the other helpers' standalone benchmark scripts, when present."""
    out = {}
    args = {"analysis.py": [], "grading.py": ["--students", "8"] if quick else [],
            "checker.py": ["--repeat", "2"] if quick else []}
    for name in ("analysis.py", "grading.py", "checker.py"):
        path = HERE / name
        if not path.exists():
            out[name] = {"status": "absent"}
            continue
        t = time.perf_counter()
        r = subprocess.run([sys.executable, str(path)] + args[name], capture_output=True,
                           text=True, cwd=ROOT)
        out[name] = {"status": "ok" if r.returncode == 0 else f"exit {r.returncode}",
                     "seconds": time.perf_counter() - t, "stdout_tail": r.stdout[-4000:]}
    return out


# =======================================================================================
# report
# =======================================================================================
def _num(x):
    return f"{x:,.0f}" if x >= 100 else f"{x:.1f}" if x >= 10 else f"{x:.3g}"


def _cell(row):
    if row["status"] != "ok":
        return row["status"]
    s = row.get("us_per_config") or row.get("us_per_call")
    return f"{_num(s['median'])} [{_num(s['q1'])}–{_num(s['q3'])}]"


def table(results, sections):
    lines = []
    for sec in sections:
        rows = [r for r in results if r["section"] == sec]
        if not rows:
            continue
        impls = list(dict.fromkeys(r["implementation"] for r in rows))
        unit = "µs per call" if "us_per_call" in rows[0] else "µs per configuration"
        lines.append(f"\n## {sec} — {unit}, median [IQR] over repeats")
        keyname = "model" if sec == "growth" else "operation"
        keys = list(dict.fromkeys((r[keyname], r["operation"]) if sec == "growth" else r[keyname]
                                  for r in rows))
        w0 = max(len(str(k if sec != "growth" else f"{k[0]}: {k[1]}")) for k in keys) + 2
        cells_all = [_cell(r) for r in rows]
        w = max([len(i) for i in impls] + [len(c) for c in cells_all]) + 2
        head = "".ljust(w0) + "".join(i.ljust(w) for i in impls)
        lines.append(head.rstrip())
        for k in keys:
            if sec == "growth":
                sel = [r for r in rows if (r["model"], r["operation"]) == k]
                label = f"{k[0]}: {k[1]}"
            else:
                sel = [r for r in rows if r["operation"] == k]
                label = k
            cells = {r["implementation"]: _cell(r) for r in sel}
            row = label.ljust(w0) + "".join(cells.get(i, "").ljust(w) for i in impls)
            lines.append(row.rstrip())
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true", help="fewer repeats (under two minutes)")
    g.add_argument("--smoke", action="store_true", help="tiny sizes: proves the script runs")
    ap.add_argument("--json", default=str(HERE / "results" / "latest.json"),
                    help="where to write the JSON report (default: %(default)s)")
    ap.add_argument("--all", action="store_true",
                    help="also run benchmarks/analysis.py and benchmarks/grading.py")
    ap.add_argument("--sections", nargs="+", choices=SECTIONS, default=list(SECTIONS),
                    metavar="SECTION", help="run only these sections (default: all of "
                    f"{', '.join(SECTIONS)}); the ratios and targets of the others are n/a")
    a = ap.parse_args(argv)
    mode = "smoke" if a.smoke else "quick" if a.quick else "full"
    cfg = MODES[mode]
    t0 = time.perf_counter()
    report = {"mode": mode, "machine": machine(),
              "config": {k: (list(v) if isinstance(v, range) else v) for k, v in cfg.items()},
              "results": []}
    res = report["results"]
    runners = {"puma560_batch": puma_batch, "interactive": interactive,
               "trajectory": trajectory, "growth": growth, "symbolic": lambda cfg, res: symbolic(cfg)}
    for name in SECTIONS:
        report[name] = runners[name](cfg, res) if name in a.sections else {}
    if a.all:
        report["extras"] = extras(mode != "full")

    def med(op, impl):
        for r in res:
            if (r["section"], r["operation"], r["implementation"]) == ("puma560 batch", op, impl):
                return r["us_per_config"]["median"] if r["status"] == "ok" else None
        return None

    def ratio(a, b):
        return a / b if a is not None and b else None

    pin_ref = med("M+S+K+Q_G", "Pinocchio")
    d, c = med("M+S+K+Q_G", "lelib direct"), med("M+S+K+Q_G", "lelib compiled")
    rnea, rtb = med("Q_D (inverse dynamics)", "Pinocchio"), med("Q_D (inverse dynamics)",
                                                                 "roboticstoolbox")
    inter, gr = report["interactive"], report["growth"]
    report["ratios"] = {
        "direct_vs_pinocchio": ratio(d, pin_ref),
        "compiled_vs_pinocchio": ratio(c, pin_ref),
        "four_calls_vs_pinocchio": ratio(med("M, S, K, Q_G (4 calls)", "lelib direct"), pin_ref),
        "direct_qd_vs_rnea": ratio(med("Q_D (inverse dynamics)", "lelib direct"), rnea),
        "compiled_qd_vs_rnea": ratio(med("Q_D (inverse dynamics)", "lelib compiled"), rnea),
        "compiled_qd_vs_rtb": ratio(med("Q_D (inverse dynamics)", "lelib compiled"), rtb),
        "compiled_n1_vs_pinocchio": ratio(inter.get("compiled_n1_us"), inter.get("pinocchio_n1_us")),
        "direct_n1_vs_pinocchio": ratio(inter.get("interactive_us"), inter.get("pinocchio_n1_us")),
        "rk4_step_vs_aba": ratio(inter.get("rk4_step_us"), inter.get("aba_n1_us")),
        "reference": "Pinocchio crba + computeCoriolisMatrix + computeGeneralizedGravity (rnea "
                     f"for Q_D, aba for RK4), PUMA 560, N = {cfg['N']} (or N = 1), medians",
    }
    report["growth_exponent"] = gr.get("exponent")
    rt = report["ratios"]
    values = {"direct_vs_pinocchio": rt["direct_vs_pinocchio"],
              "compiled_vs_pinocchio": rt["compiled_vs_pinocchio"],
              "interactive_us": inter.get("interactive_us"),
              "trajectory_ms": report["trajectory"].get("trajectory_ms"),
              "growth_exponent": gr.get("exponent"),
              **{k: report["symbolic"].get(k) for k in ("paper_coefficients_s",
                                                          "puma_symbolic_cse_s", "puma_compile_s",
                                                          "puma_coefficients_s",
                                                          "ur5_coefficients_s")},
              **{k: rt[k] for k in ("four_calls_vs_pinocchio", "direct_qd_vs_rnea",
                                    "compiled_qd_vs_rnea", "compiled_qd_vs_rtb",
                                    "compiled_n1_vs_pinocchio", "direct_n1_vs_pinocchio",
                                    "rk4_step_vs_aba")},
              "numeric_ms": inter.get("numeric_ms"),
              "compiled_vs_direct_growth": gr.get("compiled_vs_direct_worst")}
    report["targets"] = [
        {"name": k, "value": values[k], "limit": lim, "unit": unit, "what": what,
         "met": (values[k] is not None and values[k] <= lim) if values[k] is not None else None}
        for k, (lim, unit, what) in TARGETS.items()]
    report["machine"]["load_average_end"] = list(os.getloadavg())
    report["seconds"] = time.perf_counter() - t0

    m = report["machine"]
    print(f"lelib benchmarks ({mode}) — {m.get('cpu', m['processor'])}, {m['cores']} cores, "
          f"Python {m['python']}, numpy {m['numpy']}, sympy {m['sympy']}, Pinocchio {m['pin']}, "
          f"roboticstoolbox {m['roboticstoolbox_python']}; load average "
          f"{m['load_average_start'][0]:.2f} → {m['load_average_end'][0]:.2f}")
    print(table(res, ["puma560 batch", "interactive (N = 1)", "trajectory", "growth"]))
    print("\n## ratios (PUMA 560, medians of the same run; reference: Pinocchio's crba + "
          "computeCoriolisMatrix + computeGeneralizedGravity, rnea for Q_D, aba for RK4)")
    for k, v in report["ratios"].items():
        if k != "reference":
            print(f"  {k}: {v:.2f}" if v is not None else f"  {k}: n/a")
    gr = report["growth"]
    fmt = lambda x: "n/a" if x is None else f"{x:.2f}"
    if gr:
        print(f"\n## growth: per-configuration cost ∝ n^{fmt(gr['exponent'])} (n = {gr['n'][0]}…"
              f"{gr['n'][-1]}); n ≥ {gr['large_n_from']}: direct n^{fmt(gr['exponent_large_n'])}"
              + (f", Pinocchio n^{fmt(gr.get('pinocchio_exponent_large_n'))}" if "pinocchio_us" in gr
                 else "")
              + f"; floor (smallest n): direct {gr['floor_us']:.3g} µs"
              + (f", Pinocchio {gr['pinocchio_floor_us']:.3g} µs" if "pinocchio_us" in gr else "")
              + (f"; compiled / direct at worst {fmt(gr.get('compiled_vs_direct_worst'))} "
                 f"(generated code up to n = {gr['max_generated_joints']['c']} with C, "
                 f"{gr['max_generated_joints']['numpy']} with numpy; beyond: the direct engine)"
                 if "compiled_us" in gr else ""))
    loads = {k: report[k].get("load") for k in ("puma560_batch", "interactive", "trajectory",
                                                 "growth", "symbolic") if report[k]}
    print("\n## machine load (1-minute load average after each section): "
          + ", ".join(f"{k} {v}" for k, v in loads.items() if v is not None))
    print("\n## symbolic / compile")
    for k, v in report["symbolic"].items():
        print(f"  {k}: {v:.3g}" if isinstance(v, float) else f"  {k}: {v}")
    print("\n## targets")
    for t in report["targets"]:
        v = t["value"]
        mark = "—" if t["met"] is None else ("met" if t["met"] else "NOT met")
        vs = "n/a" if v is None else f"{v:.3g}"
        print(f"  {t['what']}: {vs} {t['unit']} (limit {t['limit']:g} {t['unit']}) {mark}")
    print(f"\n({report['seconds']:.1f} s)")
    out = Path(a.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=1))
    print(f"JSON: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
