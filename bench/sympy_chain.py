#!/usr/bin/env python3
"""Reference derivation of the N-link 3D chain with sympy.physics.mechanics.

This is the baseline Ossicle's benchmark compares against: the same model,
derived the way a researcher would do it with KanesMethod, timed, and
(optionally) evaluated numerically so Ossicle's M(q) u' = F(q, u) can be
checked entry by entry.

Usage:
    python3 bench/sympy_chain.py --links N [--state state.json] [--timeout S]

Prints exactly one JSON object on stdout. Exit codes: 0 ok, 1 error,
2 derivation timed out.
"""

import argparse
import json
import signal
import sys
import time

import mpmath
import sympy as sm
import sympy.physics.mechanics as me

# Per-link parameter names; their numeric defaults for link k (1-based).
PARAM_DEFAULTS = {
    "m": lambda k: 1.0 + 0.1 * k,
    "l": lambda k: 0.5,
    "a": lambda k: 0.25,
    "b": lambda k: 0.05,
    "Ixx": lambda k: 0.02,
    "Iyy": lambda k: 0.03,
    "Izz": lambda k: 0.025,
    "Ixy": lambda k: 0.001,
    "Iyz": lambda k: -0.002,
    "Izx": lambda k: 0.0015,
    "k": lambda k: 2.0,
    "c": lambda k: 0.1,
}
G_DEFAULT = 9.81

# Evaluation runs in mpmath at this many digits so that the reported doubles
# are the correctly rounded values of the exact expressions at the given
# (double) inputs, free of the cancellation error a float evaluation of the
# large sympy expressions would add. That makes this a reference, not a peer.
EVAL_DPS = 40


class DerivationTimeout(BaseException):
    # Not an Exception, so a broad "except Exception" inside sympy cannot
    # swallow the alarm and let the derivation run on past the deadline.
    pass


class Parser(argparse.ArgumentParser):
    # argparse exits with 2 on bad usage, which would collide with our
    # "timed out" code; usage errors are ordinary errors here.
    def error(self, message):
        sys.stderr.write(f"sympy_chain.py: {message}\n")
        sys.exit(1)


def make_params(n_links):
    """Symbols for all parameters, keyed by their JSON names (m_1, ..., g)."""
    params = {}
    for k in range(1, n_links + 1):
        for base in PARAM_DEFAULTS:
            name = f"{base}_{k}"
            params[name] = sm.Symbol(name, real=True)
    params["g"] = sm.Symbol("g", real=True)
    return params


def derive(n_links, p):
    """Build the chain and run Kane's method. Everything here is timed."""
    n = 3 * n_links
    q = me.dynamicsymbols(f"q0:{n}")
    u = me.dynamicsymbols(f"u0:{n}")
    kd = [u[i] - q[i].diff(me.dynamicsymbols._t) for i in range(n)]

    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)

    bodies, loads = [], []
    parent, joint = N, O
    for k in range(1, n_links + 1):
        i = 3 * (k - 1)
        # Body-fixed z-y-x sequence, one simple rotation per angle.
        La = parent.orientnew(f"La_{k}", "Axis", [q[i], parent.z])
        Lb = La.orientnew(f"Lb_{k}", "Axis", [q[i + 1], La.y])
        L = Lb.orientnew(f"L_{k}", "Axis", [q[i + 2], Lb.x])

        G = joint.locatenew(f"G_{k}", p[f"a_{k}"] * L.x + p[f"b_{k}"] * L.y)
        G.v2pt_theory(joint, N, L)
        I = me.inertia(L, p[f"Ixx_{k}"], p[f"Iyy_{k}"], p[f"Izz_{k}"],
                       p[f"Ixy_{k}"], p[f"Iyz_{k}"], p[f"Izx_{k}"])
        bodies.append(me.RigidBody(f"B_{k}", G, L, p[f"m_{k}"], (I, G)))
        loads.append((G, -p[f"m_{k}"] * p["g"] * N.z))

        nxt = joint.locatenew(f"J_{k + 1}", p[f"l_{k}"] * L.x)
        nxt.v2pt_theory(joint, N, L)
        parent, joint = L, nxt

    kane = me.KanesMethod(N, q_ind=q, u_ind=u, kd_eqs=kd)
    kane.kanes_equations(bodies, loads)
    return q, u, kane.mass_matrix, kane.forcing


def add_springs_dampers(n_links, p, q, u, F):
    """Torsional spring and damper on every angle, outside the timed part
    (Ossicle gets these from its potential and Rayleigh functions)."""
    F = F.copy()
    for i in range(3 * n_links):
        k = i // 3 + 1
        F[i] += -p[f"k_{k}"] * q[i] - p[f"c_{k}"] * u[i]
    return F


def load_state(path, n_links, params):
    with open(path) as fh:
        state = json.load(fh)
    n = 3 * n_links
    qv, uv = state.get("q"), state.get("u")
    if not isinstance(qv, list) or not isinstance(uv, list) \
            or len(qv) != n or len(uv) != n:
        raise ValueError(f"state needs 'q' and 'u' lists of length {n}")
    values = {f"{b}_{k}": f(k) for k in range(1, n_links + 1)
              for b, f in PARAM_DEFAULTS.items()}
    values["g"] = G_DEFAULT
    for name, val in (state.get("parameters") or {}).items():
        if name not in params:
            raise ValueError(f"unknown parameter '{name}'")
        values[name] = val
    return [float(x) for x in qv], [float(x) for x in uv], values


def evaluate(q, u, M, F, params, qv, uv, pvals, time_reps=0):
    """Numeric M and F at one state; returns (M, F, setup_s, eval_s, float_us).

    float_us: with time_reps > 0, the median time of one float evaluation of M and
    F through lambdify(modules="math") -- what a sympy user's simulation would call
    per right-hand side (without even the linear solve) -- else None."""
    t0 = time.perf_counter()
    # lambdify wants plain symbols, not q_i(t); derivatives are already gone.
    qs = sm.symbols(f"qs0:{len(q)}", real=True)
    us = sm.symbols(f"us0:{len(u)}", real=True)
    to_plain = dict(zip(q, qs)) | dict(zip(u, us))
    Mp, Fp = M.xreplace(to_plain), F.xreplace(to_plain)
    leftover = (Mp.free_symbols | Fp.free_symbols) \
        - set(qs) - set(us) - set(params.values())
    if leftover or Mp.atoms(sm.Derivative) or Fp.atoms(sm.Derivative):
        raise RuntimeError(f"unexpected terms left in M/F: {leftover}")
    names = sorted(params)
    args = list(qs) + list(us) + [params[nm] for nm in names]
    # cse keeps the generated code small enough to compile for large N.
    fM = sm.lambdify(args, Mp, modules="mpmath", cse=True)
    fF = sm.lambdify(args, Fp, modules="mpmath", cse=True)
    setup_s = time.perf_counter() - t0

    t0 = time.perf_counter()
    with mpmath.workdps(EVAL_DPS):
        # float -> mpf is exact, so inputs are exactly the given doubles.
        x = [mpmath.mpf(v) for v in qv + uv] + \
            [mpmath.mpf(pvals[nm]) for nm in names]
        Mn, Fn = fM(*x), fF(*x)
        Mout = [[float(Mn[i, j]) for j in range(Mn.cols)]
                for i in range(Mn.rows)]
        Fout = [float(Fn[i, 0]) for i in range(Fn.rows)]
    eval_s = time.perf_counter() - t0
    float_us = None
    if time_reps > 0:
        gM = sm.lambdify(args, list(Mp), modules="math", cse=True)
        gF = sm.lambdify(args, list(Fp), modules="math", cse=True)
        xf = list(qv) + list(uv) + [pvals[nm] for nm in names]
        samples = []
        for _ in range(5):
            t1 = time.perf_counter()
            for _ in range(time_reps):
                gM(*xf)
                gF(*xf)
            samples.append((time.perf_counter() - t1) / time_reps * 1e6)
        float_us = sorted(samples)[2]
    return Mout, Fout, setup_s, eval_s, float_us


def main():
    ap = Parser(description=__doc__.splitlines()[0])
    ap.add_argument("--links", type=int, required=True)
    ap.add_argument("--state", help="JSON with q, u (and parameters)")
    ap.add_argument("--timeout", type=float, default=None,
                    help="give up if the derivation takes longer (s)")
    ap.add_argument("--time-eval", type=int, default=0, metavar="REPS",
                    help="also time float evaluation of M and F (REPS calls x 5)")
    args = ap.parse_args()
    if args.links < 1:
        ap.error("--links must be >= 1")
    n_links = args.links

    params = make_params(n_links)
    # Read the state first so a bad file fails before a long derivation.
    state = load_state(args.state, n_links, params) if args.state else None

    def on_alarm(signum, frame):
        raise DerivationTimeout()

    if args.timeout is not None and args.timeout > 0:
        signal.signal(signal.SIGALRM, on_alarm)
        signal.setitimer(signal.ITIMER_REAL, args.timeout)
    try:
        t0 = time.perf_counter()
        q, u, M, F = derive(n_links, params)
        derive_s = time.perf_counter() - t0
    except DerivationTimeout:
        print(json.dumps({"links": n_links, "timeout": True}))
        sys.exit(2)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)

    out = {"links": n_links, "n": 3 * n_links,
           "sympy_version": sm.__version__, "derive_s": derive_s}
    if state is not None:
        F = add_springs_dampers(n_links, params, q, u, F)
        Mn, Fn, setup_s, eval_s, float_us = evaluate(
            q, u, M, F, params, *state, time_reps=args.time_eval)
        out.update(eval_setup_s=setup_s, eval_s=eval_s, M=Mn, F=Fn)
        if float_us is not None:
            out.update(float_eval_us=float_us)
    print(json.dumps(out))


if __name__ == "__main__":
    try:
        main()
    except SystemExit:
        raise
    except BaseException as exc:  # noqa: BLE001 - report anything, exit 1
        sys.stderr.write(f"sympy_chain.py: {type(exc).__name__}: {exc}\n")
        sys.exit(1)
