# Usage: OSSICLE=build/runtime/ossicle OUT=/tmp/map python3 map.py  (one core; ~3 min)
# Coarse paper-3 map: for each frequency the lowest SPL at which the incudo-malleal
# joint of model 3 opens, per plane. Before any release the locked system's reactions
# scale with the pressure (checked), so one run at a reference level gives each plane's
# threshold L* = Lref + 20 log10(Mo / R_peak); then a bisection with `ossicle joint`
# itself (release or not) brackets the first opening to 0.05 dB.
import csv, json, math, subprocess, sys, os
O = os.environ.get("OSSICLE", "ossicle")  # the program
MODEL = sys.argv[1] if len(sys.argv) > 1 else "middle_ear_model_3"
freqs = [125, 250, 500, 1000, 2000, 4000, 8000]
out = os.environ.get("OUT", ".")  # runs and the CSV go here
def run(f, L, tag):
    periods = 40
    dur = max(30.0, periods * 1000.0 / f)   # ms, >= 40 periods
    ramp = max(2.0, 4 * 1000.0 / f)
    d = f"{out}/run_{tag}"
    dt = min(0.005, 1000.0 / f / 40)
    r = subprocess.run([O, "joint", MODEL, "--locked", "z8,z9,z10",
                        "--burst", f"{f}Hz@{L}dB:{dur + 10}ms:{ramp}ms", "--for", f"{dur}ms",
                        "--dt", f"{dt}ms", "--no-plot", "--out", d, "-q"],
                       capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError(r.stderr)
    stem = [x for x in os.listdir(d) if x.endswith(".joint.json")][0][:-len(".json")]
    tr = list(csv.reader(open(f"{d}/{stem}.transitions.csv")))
    rel = [row for row in tr[1:] if len(row) > 2 and row[2] == "released"]
    rows = list(csv.reader(open(f"{d}/{stem}.csv")))
    head = rows[0]
    idx = {c: head.index(next(h for h in head if h.startswith("R_" + c + " "))) for c in ("z8", "z9", "z10")}
    t = [float(r_[0]) for r_ in rows[1:]]
    peaks, late = {}, {}
    for c, k in idx.items():
        v = [abs(float(r_[k])) for r_ in rows[1:] if r_[k] not in ("nan", "NaN")]
        peaks[c] = max(v) if v else float("nan")
        v2 = [abs(float(r_[k])) for tt, r_ in zip(t, rows[1:]) if tt > 0.5 * dur and r_[k] not in ("nan", "NaN")]
        late[c] = max(v2) if v2 else float("nan")
    return rel, peaks, late, dur
Mo = 0.72
Lref = 100.0
res = []
for f in freqs:
    rel, peaks, late, dur = run(f, Lref, f"{f}_ref")
    assert not rel
    rel2, peaks2, _, _ = run(f, Lref - 20, f"{f}_lin")
    lin = max(abs(peaks2[c] * 10 / peaks[c] - 1) for c in peaks)
    est = {c: Lref + 20 * math.log10(Mo / peaks[c]) for c in peaks}
    est_ss = {c: Lref + 20 * math.log10(Mo / late[c]) for c in late}
    first = min(est, key=est.get)
    # bisection on the full joint simulation: lowest level with a release
    lo, hi = est[first] - 1.0, est[first] + 1.0
    assert not run(f, lo, f"{f}_lo")[0], (f, lo)
    assert run(f, hi, f"{f}_hi")[0], (f, hi)
    while hi - lo > 0.05:
        mid = 0.5 * (lo + hi)
        if run(f, mid, f"{f}_mid")[0]: hi = mid
        else: lo = mid
    rel, _, _, _ = run(f, hi, f"{f}_at")
    plane = {"8": "yaw z8", "9": "pitch z9", "10": "roll z10"}
    coords = [r_[1] for r_ in rel]
    res.append(dict(f=f, L_open=hi, first_plane=coords[0], est=est, est_ss=est_ss, linearity=lin, dur=dur))
    print(f, "Hz: opens at %.2f dB in %s; per-plane estimates (whole run) z8 %.2f z9 %.2f z10 %.2f; steady-state z8 %.2f z9 %.2f z10 %.2f; linearity %.1e"
          % (hi, coords[0], est["z8"], est["z9"], est["z10"], est_ss["z8"], est_ss["z9"], est_ss["z10"], lin), flush=True)
with open(f"{out}/{MODEL.replace(':','_')}_opening_map.csv", "w") as fo:
    fo.write("frequency [Hz],L_open [dB SPL],first plane,L_z8 [dB SPL],L_z9 [dB SPL],L_z10 [dB SPL],L_z8_steady [dB SPL],L_z9_steady [dB SPL],L_z10_steady [dB SPL]\n")
    for r_ in res:
        fo.write("%g,%.3f,%s,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f\n" % (r_["f"], r_["L_open"], r_["first_plane"], r_["est"]["z8"], r_["est"]["z9"], r_["est"]["z10"], r_["est_ss"]["z8"], r_["est_ss"]["z9"], r_["est_ss"]["z10"]))
