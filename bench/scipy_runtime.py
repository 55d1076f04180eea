#!/usr/bin/python3
"""The baseline of bench_runtime (issue 4): what a researcher without Ossicle would
write to run the published linear equations of model 3 (thesis section 4.3.4) —
SciPy's solve_ivp for the transient and a vectorised numpy.linalg.solve for the
frequency sweep, on the same data file Ossicle reads (models/thesis/model_3.toml).

  M u' + C u + K q = B p(t),   q' = u,   B = Ad on row q1 (Ad = 60 mm^2),

in mg, mm, ms with the pressure p in kPa (= Pa * 1e-3). The coefficient of each term
is `corrected` where present, else `value` (the file's header says so). The joint
terms of [joint.*] are left out: bench_runtime switches them off on its side too,
so both sides solve the same linear ODE.

Prints one JSON object on stdout; bench_runtime.cpp parses it. Every time is a
median over --repeats (transient) or --sweep-repeats (sweep) runs of the solve
alone (reading the file and building M, C, K, B are not timed on either side).
"""
import argparse
import json
import math
import statistics
import sys
import time
import tomllib


def read_model(path):
    """M, C, K (n x n) and the eardrum column b (n) of the printed equations."""
    import numpy as np

    with open(path, "rb") as f:
        doc = tomllib.load(f)
    names = [c["q"] for c in doc["coordinate"]]
    index = {q: i for i, q in enumerate(names)}
    n = len(names)

    def matrix(key):
        A = np.zeros((n, n))
        for row, table in doc[key].items():
            for term in table["terms"]:
                A[index[row], index[term["col"]]] += term.get("corrected", term["value"])
        return A

    b = np.zeros(n)
    b[index["q1"]] = 60.0  # Ad, mm^2: force in mN per kPa on the eardrum particle
    return names, matrix("M"), matrix("C"), matrix("K"), b


def median_time(run, repeats):
    """Median wall time, median CPU time of this process (less affected by other
    processes on a shared machine), and the last result."""
    times, cpu, result = [], [], None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        result = run()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(times), statistics.median(cpu), times, result


def transient(args, M, C, K, b, out):
    import numpy as np
    from scipy.integrate import solve_ivp

    n = M.shape[0]
    # The printed M is symmetric only to its rounding (m_4,10 = 35.301, m_10,4 =
    # 35.3007); Ossicle's transient factors it by Cholesky, which reads the upper
    # triangle of the row-major table, so that symmetric matrix is the one integrated.
    # Use it here too, or the two sides would solve equations 1e-5 apart.
    M = np.triu(M) + np.triu(M, 1).T
    # First-order form x' = A x + e p(t), x = (q, u), with M^-1 applied once up front:
    # the fastest right-hand side numpy offers here (one 2n x 2n product per call).
    Minv = np.linalg.inv(M)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Minv @ K
    A[n:, n:] = -Minv @ C
    e = np.concatenate((np.zeros(n), Minv @ b))
    w = 2 * math.pi * args.tone_hz * 1e-3  # rad per ms
    amplitude_kpa = args.amplitude_pa * 1e-3

    def rhs(t, x):
        return A @ x + e * (amplitude_kpa * math.sin(w * t))

    steps = round(args.duration / args.output_step)
    t_eval = np.arange(steps + 1) * args.output_step  # the same grid as Ossicle's
    x0 = np.zeros(2 * n)
    for method in args.methods.split(","):
        def run():
            return solve_ivp(rhs, (0.0, args.duration), x0, method=method, t_eval=t_eval,
                             rtol=args.tol, atol=args.tol)
        med, cpu, times, sol = median_time(run, args.repeats)
        if not sol.success:
            out["transient"][method] = {"error": sol.message}
            continue
        out["transient"][method] = {
            "median_s": med, "cpu_s": cpu, "times_s": times, "nfev": int(sol.nfev),
            "steps": int(len(sol.t)),  # samples returned (solve_ivp does not count steps)
            "t": sol.t.tolist(), "x": sol.y.T.tolist(),  # sample-major: x[k] = (q, u) at t[k]
        }


def sweep(args, M, C, K, b, out):
    import numpy as np

    N = args.sweep_points
    # the grid of runtime::frequency_grid, term by term
    f = np.array([args.f_from * (args.f_to / args.f_from) ** (k / (N - 1)) for k in range(N)])
    w = 2 * math.pi * f * 1e-3  # rad per ms
    rhs = (b * 1e-3).astype(complex)  # per Pa: 1 Pa = 1e-3 kPa

    def run():
        # (K - w^2 M + i w C) X = B, stacked (N, n, n) and solved in one call
        D = K[None, :, :] - (w * w)[:, None, None] * M[None, :, :] + 1j * w[:, None, None] * C[None, :, :]
        return np.linalg.solve(D, np.broadcast_to(rhs, (N, rhs.size))[..., None])[..., 0]

    med, cpu, times, X = median_time(run, args.sweep_repeats)
    out["sweep"] = {"median_s": med, "cpu_s": cpu, "times_s": times, "points": N,
                    "re": X.real.tolist(), "im": X.imag.tolist()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--toml", required=True)
    ap.add_argument("--duration", type=float, default=100.0, help="ms")
    ap.add_argument("--output-step", type=float, default=0.1, help="ms")
    ap.add_argument("--tone-hz", type=float, default=1000.0)
    ap.add_argument("--amplitude-pa", type=float, default=2.0 ** 0.5 * 2.0)
    ap.add_argument("--tol", type=float, default=1e-9, help="rtol and atol")
    ap.add_argument("--methods", default="RK45,DOP853")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--sweep-points", type=int, default=10000)
    ap.add_argument("--sweep-repeats", type=int, default=20)
    ap.add_argument("--from", dest="f_from", type=float, default=100.0)
    ap.add_argument("--to", dest="f_to", type=float, default=10000.0)
    ap.add_argument("--skip-transient", action="store_true")
    args = ap.parse_args()

    out = {"python": sys.version.split()[0], "numpy": None, "scipy": None, "transient": {}}
    try:
        import numpy
        out["numpy"] = numpy.__version__
    except ImportError as e:
        out["missing"] = f"numpy: {e}"
        print(json.dumps(out))
        return
    names, M, C, K, b = read_model(args.toml)
    out["coordinates"] = names
    try:
        import scipy
        out["scipy"] = scipy.__version__
    except ImportError as e:
        out["missing"] = f"scipy: {e}"
    if out["scipy"] and not args.skip_transient:
        transient(args, M, C, K, b, out)
    sweep(args, M, C, K, b, out)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
