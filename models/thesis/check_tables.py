#!/usr/bin/env python3
"""Check the transcribed section-4.3 equations (models/thesis/*.toml).

Pure Python (3.11+, tomllib); no third-party packages. Reads the four model
files next to this script, then prints:

  * schema problems (unknown columns, value != float(printed), duplicates, ...);
  * every asymmetry of M, K and C, as printed and after the corrections;
  * the particle rows q1, q2, q3 (the Kringlebotn network: eardrum, cavity,
    suspension) compared across all four models;
  * the node balance of the eardrum particle q1, which has no spring or damper
    to ground: k11 + k12 + k13 + k14 = 0 and c11 + c13 + c14 = 0;
  * model 3 restricted to z8 = z9 = z10 = 0 (rows and columns q8, q9, q10
    removed, joint terms dropped) against model 2;
  * the stapes line of the 3D models: the cochlear spring and damper act on
    the stapes displacement along n1, which moves with the u11 column of M, so
    k_j,11 = k_4,11 * m_j,11 / m_11,11 (and the same for C) for the ossicular
    columns j other than q4 and q11;
  * the eigenvalues of the corrected M (must be positive definite) and of K
    and C (a passive network: positive semi-definite), within rounding;
  * for information, the umbo-to-ground spring and damper implied by row q4;
  * with --text, the transcription itself: section 4.3 of the thesis text is
    parsed independently and every row must list the same printed numbers in
    the same order (and the same joint terms) as the TOML files.

Two printed numbers "agree" when they differ by no more than the sum of their
half last-printed-digits (a number not printed is an exact 0). A difference
inside that bound is reported as "rounding"; beyond it as "MISMATCH". The
as-printed pass shows the misprints (with the id of the correction that
resolves each); only problems left after the corrections fail the run.

Usage: python3 models/thesis/check_tables.py [-v] [--text SEED]
  -v           also list every comparison that agrees exactly or within rounding
  --text SEED  the thesis text, e.g. /work/shared/seed/000_d99acc2462c33969.txt
Exit status: 0 when the corrected tables pass every check, 1 otherwise.
"""

import math
import pathlib
import sys
import tomllib

HERE = pathlib.Path(__file__).resolve().parent
MODEL_FILES = ["model_2d.toml", "model_1.toml", "model_2.toml", "model_3.toml"]
SCHEMA = "ossicle-thesis-equations/1"
MATRICES = ("M", "K", "C")
PARTICLE_ROWS = ("q1", "q2", "q3")


# ---- numbers as printed -------------------------------------------------------

def half_ulp(printed):
    """Half a unit of the last printed digit ("1743." -> 0.5, ".3600" -> 5e-5)."""
    if printed == "":
        return 0.0  # a term that is not printed is an exact zero
    digits = printed.lstrip("+-")
    decimals = len(digits.split(".", 1)[1]) if "." in digits else 0
    return 0.5 * 10.0 ** (-decimals)


class Entry:
    """One coefficient: the printed text, its value, and the value to use."""

    def __init__(self, printed, value, corrected=None, fix=None):
        self.printed = printed
        self.value = value
        self.corrected = corrected
        self.fix = fix

    def get(self, corrected):
        if corrected and self.corrected is not None:
            return self.corrected
        return self.value

    def tol(self, corrected):
        # a correction to 0 (a term that should not be printed) is exact; any
        # other corrected value keeps the precision of the printed number
        if corrected and self.corrected is not None:
            if self.corrected == 0.0:
                return 0.0
            return half_ulp(self.printed) if self.printed else 0.0
        return half_ulp(self.printed)


ZERO = Entry("", 0.0)


# ---- loading and schema --------------------------------------------------------

class Model:
    def __init__(self, path):
        self.path = path
        with open(path, "rb") as f:
            self.data = tomllib.load(f)
        self.id = self.data["model"]["id"]
        self.coords = [c["q"] for c in self.data["coordinate"]]
        self.problems = []
        self.mat = {name: {} for name in MATRICES}  # name -> {(row, col): Entry}
        self.count = {name: 0 for name in MATRICES}
        self.joint = self.data.get("joint", {})
        self._load()

    def _problem(self, where, what):
        self.problems.append(f"{self.path.name}: {where}: {what}")

    def _load(self):
        if self.data.get("schema") != SCHEMA:
            self._problem("schema", f"expected {SCHEMA!r}, got {self.data.get('schema')!r}")
        for name in MATRICES:
            rows = self.data.get(name, {})
            for row in self.coords:
                if row not in rows:
                    self._problem(f"{name}.{row}", "row missing")
            for row, table in rows.items():
                if row not in self.coords:
                    self._problem(f"{name}.{row}", "row is not a coordinate of the model")
                for term in table.get("terms", []):
                    self._load_term(name, row, term)
        for row, j in self.joint.items():
            if row not in self.coords:
                self._problem(f"joint.{row}", "row is not a coordinate of the model")
            for key in ("rupture_moment", "stiffness"):
                if float(j[key + "_printed"]) != j[key]:
                    self._problem(f"joint.{row}.{key}", f"{j[key]} != printed {j[key + '_printed']!r}")

    def _load_term(self, name, row, term):
        where = f"{name}.{row}.{term.get('col')}"
        col, printed, value = term.get("col"), term.get("printed"), term.get("value")
        if col not in self.coords:
            self._problem(where, "column is not a coordinate of the model")
            return
        if not isinstance(printed, str) or not isinstance(value, (int, float)):
            self._problem(where, "needs a string `printed` and a number `value`")
            return
        expect = float(printed) if printed else 0.0
        if expect != value:
            self._problem(where, f"value {value} != float(printed {printed!r})")
        if (row, col) in self.mat[name]:
            self._problem(where, "column listed twice in the row")
        corrected, fix = term.get("corrected"), term.get("fix")
        if (corrected is None) != (fix is None):
            self._problem(where, "`corrected` and `fix` go together")
        if printed == "" and corrected is None:
            self._problem(where, "an unprinted term must carry a correction")
        self.mat[name][(row, col)] = Entry(printed, float(value), corrected, fix)
        if printed:
            self.count[name] += 1

    def entry(self, name, row, col):
        return self.mat[name].get((row, col), ZERO)

    def corrections(self):
        return sorted(((e.fix, name, r, c, e) for name in MATRICES
                       for (r, c), e in self.mat[name].items() if e.fix),
                      key=lambda t: t[0])


# ---- comparison ----------------------------------------------------------------

class Report:
    def __init__(self, verbose):
        self.verbose = verbose
        self.failures = 0
        self.within = 0  # derived checks that agree within rounding

    def summary(self):
        if self.within and not self.verbose:
            print(f"  ({self.within} derived checks agree within the printed rounding; -v lists them)")
        self.within = 0

    def section(self, title):
        print(f"\n== {title}")

    def compare(self, label, a, b, corrected):
        """Compare two entries; print anything that is not an exact match."""
        va, vb = a.get(corrected), b.get(corrected)
        diff = abs(va - vb)
        bound = a.tol(corrected) + b.tol(corrected) + 1e-9
        fixes = ",".join(sorted({e.fix for e in (a, b) if e.fix}))
        if diff < 1e-12:
            if self.verbose:
                print(f"  ok        {label}: {va:g}")
            return
        if diff <= bound:
            print(f"  rounding  {label}: {fmt(a, corrected)} vs {fmt(b, corrected)}"
                  f" (|diff| {diff:.3g} <= {bound:.3g})")
            return
        state = "MISMATCH"
        if corrected:
            self.failures += 1
        print(f"  {state:9} {label}: {fmt(a, corrected)} vs {fmt(b, corrected)}"
              f" (|diff| {diff:.6g})" + (f" [see {fixes}]" if fixes else ""))

    def check(self, label, value, target, bound, corrected):
        """Compare a derived value with its target; quiet inside rounding unless -v."""
        diff = abs(value - target)
        if diff <= bound:
            self.within += 1
            if self.verbose:
                print(f"  {'ok' if diff <= 1e-9 else 'rounding':9} {label}:"
                      f" {value:.6g} vs {target:.6g} (|diff| {diff:.3g} <= {bound:.3g})")
            return
        if corrected:
            self.failures += 1
        print(f"  MISMATCH  {label}: {value:.6g} vs {target:.6g} (|diff| {diff:.6g} > {bound:.3g})")


def fmt(e, corrected=False):
    shown = e.printed if e.printed else "(absent)"
    if corrected and e.corrected is not None:
        return f"{e.corrected:g} (printed {shown}, {e.fix})"
    return shown


def qn(q):
    return q[1:]


# ---- the checks ----------------------------------------------------------------

def check_symmetry(rep, models, corrected):
    for m in models:
        for name in MATRICES:
            for i, r in enumerate(m.coords):
                for c in m.coords[i + 1:]:
                    rep.compare(f"{m.id} {name}[{qn(r)},{qn(c)}] vs [{qn(c)},{qn(r)}]",
                                m.entry(name, r, c), m.entry(name, c, r), corrected)


def check_particle_rows(rep, models, corrected):
    ref = models[-1]  # model 3 prints the most digits
    for m in models[:-1]:
        for name in MATRICES:
            for r in PARTICLE_ROWS:
                cols = sorted({c for (rr, c) in m.mat[name] if rr == r}
                              | {c for (rr, c) in ref.mat[name] if rr == r},
                              key=lambda q: int(q[1:]))
                for c in cols:
                    if c not in m.coords:
                        continue
                    rep.compare(f"{m.id} vs {ref.id} {name}[{qn(r)},{qn(c)}]",
                                m.entry(name, r, c), ref.entry(name, r, c), corrected)


def check_eardrum_balance(rep, models, corrected):
    for m in models:
        for name, cols in (("K", ("q1", "q2", "q3", "q4")), ("C", ("q1", "q2", "q3", "q4"))):
            es = [m.entry(name, "q1", c) for c in cols]
            total = sum(e.get(corrected) for e in es)
            bound = sum(e.tol(corrected) for e in es) + 1e-9
            rep.check(f"{m.id} {name} row 1 sum (eardrum has no ground element)",
                      total, 0.0, bound, corrected)


def check_restriction(rep, m3, m2, corrected):
    for name in MATRICES:
        for r in m2.coords:
            for c in m2.coords:
                rep.compare(f"{m3.id}|z8=z9=z10=0 vs {m2.id} {name}[{qn(r)},{qn(c)}]",
                            m3.entry(name, r, c), m2.entry(name, r, c), corrected)


def check_stapes_line(rep, m, corrected):
    ossicle = [q for q in m.coords if q not in PARTICLE_ROWS]
    m11 = m.entry("M", "q11", "q11")
    for name in ("K", "C"):
        k4 = m.entry(name, "q4", "q11")
        for q in ossicle:
            if q in ("q4", "q11"):
                continue
            mj = m.entry("M", q, "q11")
            kj = m.entry(name, q, "q11")
            ratio = mj.get(corrected) / m11.get(corrected)
            target = k4.get(corrected) * ratio
            # first-order propagation of the printed roundings
            bound = (abs(target) * (k4.tol(corrected) / abs(k4.get(corrected))
                                    + (mj.tol(corrected) / abs(mj.get(corrected)) if mj.get(corrected) else 0.0)
                                    + m11.tol(corrected) / m11.get(corrected))
                     + kj.tol(corrected) + 1e-9)
            rep.check(f"{m.id} {name}[{qn(q)},11] vs {name}[4,11]*M[{qn(q)},11]/M[11,11]",
                      kj.get(corrected), target, bound, corrected)


def eigenvalues(a):
    """Eigenvalues of a small symmetric matrix (cyclic Jacobi), ascending."""
    n = len(a)
    a = [row[:] for row in a]
    for _ in range(100):
        if sum(a[i][j] ** 2 for i in range(n) for j in range(n) if i != j) < 1e-24:
            break
        for p in range(n):
            for q in range(p + 1, n):
                if a[p][q] == 0.0:
                    continue
                theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q])
                t = math.copysign(1.0, theta) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):
                    akp, akq = a[k][p], a[k][q]
                    a[k][p], a[k][q] = c * akp - s * akq, s * akp + c * akq
                for k in range(n):
                    apk, aqk = a[p][k], a[q][k]
                    a[p][k], a[q][k] = c * apk - s * aqk, s * apk + c * aqk
    return sorted(a[i][i] for i in range(n))


def check_definiteness(rep, models):
    """M positive definite; K and C positive semi-definite within rounding.

    By Weyl's inequality the printed roundings move an eigenvalue by at most
    the Frobenius norm of the half-last-digit matrix, so an eigenvalue inside
    that band is "zero within rounding" (a mechanism or an undamped mode).
    """
    for m in models:
        for name in MATRICES:
            a = [[0.5 * (m.entry(name, r, c).get(True) + m.entry(name, c, r).get(True))
                  for c in m.coords] for r in m.coords]
            band = math.sqrt(sum(m.entry(name, r, c).tol(True) ** 2
                                 for r in m.coords for c in m.coords))
            lam = eigenvalues(a)
            if name == "M":
                # a mass matrix must be positive definite as printed
                zero, ok = 0, lam[0] > 0.0
            else:
                zero, ok = sum(1 for x in lam if abs(x) <= band), lam[0] >= -band
            if not ok:
                rep.failures += 1
            note = f"; {zero} eigenvalue(s) zero within rounding" if zero else ""
            print(f"  {'ok' if ok else 'FAIL':9} {m.id} {name}: eigenvalues"
                  f" {lam[0]:.4g} ... {lam[-1]:.6g} (rounding band {band:.2g}){note}")


def report_umbo_ground(m, corrected):
    """Spring and damper from the umbo q4 to ground implied by the printed row q4.

    Row q4 holds the eardrum coupling (column q1), the stapes line (column q11)
    and whatever ties A4 to ground. In the 3D models the stapes moves with u4
    (M[4,11] = M[11,11]) so the stapes part of k44 is k_4,11 itself; in the 2D
    model w5 is inertial and a lever of ratio n couples them, contributing
    k_4,11^2 / k_j = |k_4,11| / n with the joint spring k_j = n |k_4,11|.
    Informational: it shows what the 2D entry k44 implies for n = 1.3.
    """
    out = []
    for name in ("K", "C"):
        diag = m.entry(name, "q4", "q4").get(corrected)
        drum = m.entry(name, "q4", "q1").get(corrected)
        stapes = m.entry(name, "q4", "q11").get(corrected)
        if m.id == "model_2d":
            ground = diag + drum - abs(stapes) / 1.3
        else:
            ground = diag + drum - stapes
        out.append(f"{name} {ground:.4g}")
    lever = " (lever 1:1.3)" if m.id == "model_2d" else ""
    print(f"  {m.id}{lever}: umbo-to-ground {', '.join(out)}")


# ---- the printed text ----------------------------------------------------------

TERM = r"([+-]?)\s*(\d*\.?\d+|\d+\.)\s*(q|u)(\d+)(t?)"
JOINT = r"[+-]?\s*sign\(q(\d+)\)\(([\d.]+)\)\s*\+\s*([\d.]+)q(\d+)"


def check_against_text(rep, models, path):
    """Parse section 4.3 of the thesis text and compare every row, term by term.

    Independent of the hand transcription: the printed numbers and their order
    within each row must be identical, and so must the joint terms.
    """
    import re
    text = pathlib.Path(path).read_text(encoding="utf-8")
    body = text[text.index("4.3.1 2D model"):]
    body = body[:body.index("\nChapter 5")]
    parts = re.split(r"\n4\.3\.\d ", "\n" + body)[1:]
    if len(parts) != len(models):
        rep.failures += 1
        print(f"  PROBLEM  {path}: expected {len(models)} subsections of 4.3, got {len(parts)}")
        return
    for part, m in zip(parts, models):
        rows = 0
        failures_before = rep.failures
        for block in re.findall(r"\$\$(.*?)\$\$", part, re.S):
            for junk in ("\\begin{aligned}", "\\end{aligned}", "&", "\\\\"):
                block = block.replace(junk, " ")
            block = block.replace("\\text{sign}", "sign")
            head = re.match(r"\s*(M|F)q(\d+)\s*:?=\s*(.*)$", block, re.S)
            if not head:
                continue
            rows += 1
            kind, row, expr = head.group(1), "q" + head.group(2), head.group(3).strip()
            joints = re.findall(JOINT, expr)
            expr = re.sub(JOINT, " ", expr)
            if kind == "F":
                expr = expr[2:].rstrip().rstrip(")") if expr.startswith("-(") else expr
            leftover = re.sub(TERM, "", expr).strip()
            if leftover:
                rep.failures += 1
                print(f"  PROBLEM  {m.id} {kind}q{row[1:]}: unparsed text {leftover!r}")
            text_terms = {"M": [], "K": [], "C": []}
            for sign, num, qu, j, _ in re.findall(TERM, expr):
                mat = "M" if kind == "M" else ("K" if qu == "q" else "C")
                text_terms[mat].append(("q" + j, ("-" if sign == "-" else "") + num))
            for mat in (("M",) if kind == "M" else ("K", "C")):
                mine = [(t["col"], t["printed"]) for t in m.data[mat][row]["terms"] if t["printed"]]
                if mine != text_terms[mat]:
                    rep.failures += 1
                    print(f"  DIFFERS  {m.id} {mat}.{row}:\n    text {text_terms[mat]}\n    toml {mine}")
            for j, moment, kappa, j2 in joints:
                ours = m.joint.get("q" + j, {})
                if not (j == j2 == row[1:] and ours.get("rupture_moment_printed") == moment
                        and ours.get("stiffness_printed") == kappa):
                    rep.failures += 1
                    print(f"  DIFFERS  {m.id} joint.{row}: text sign(q{j})({moment}) + {kappa}q{j2}")
            if kind == "F" and row in m.joint and not joints:
                rep.failures += 1
                print(f"  DIFFERS  {m.id} joint.{row}: no joint terms in the text")
        expected = 2 * len(m.coords)
        if rows != expected:
            rep.failures += 1
        differing = rep.failures - failures_before
        status = "ok" if not differing else "DIFFERS"
        print(f"  {status:9} {m.id}: {rows} printed rows compared with the text (expected {expected}),"
              f" {differing} problem(s)")


def main(argv):
    args = argv[1:]
    verbose = "-v" in args
    text_path = None
    if "--text" in args:
        text_path = args[args.index("--text") + 1]
    models = [Model(HERE / f) for f in MODEL_FILES]
    by_id = {m.id: m for m in models}
    rep = Report(verbose)

    rep.section("schema")
    for m in models:
        for p in m.problems:
            rep.failures += 1
            print("  PROBLEM  " + p)
        counts = ", ".join(f"{n} {m.count[n]}" for n in MATRICES)
        total = sum(m.count.values())
        extra = f", joint rows {len(m.joint)} (2 numbers each)" if m.joint else ""
        print(f"  {m.id}: {len(m.coords)} coordinates; printed coefficients {total} ({counts}){extra};"
              f" corrections {len(m.corrections())}")

    rep.section("corrections carried by the tables")
    for m in models:
        for fix, name, r, c, e in m.corrections():
            print(f"  {fix:6} {m.id} {name}[{qn(r)},{qn(c)}]: printed {e.printed or '(absent)'} -> {e.corrected:g}")

    for corrected, what in ((False, "as printed"), (True, "with corrections")):
        rep.section(f"symmetry of M, K, C ({what})")
        check_symmetry(rep, models, corrected)
        rep.section(f"particle rows q1, q2, q3 across models ({what})")
        check_particle_rows(rep, models, corrected)
        rep.section(f"eardrum node balance ({what})")
        check_eardrum_balance(rep, models, corrected)
        rep.summary()
        rep.section(f"model 3 with z8 = z9 = z10 = 0 vs model 2 ({what})")
        check_restriction(rep, by_id["model_3"], by_id["model_2"], corrected)
        rep.section(f"stapes line of the 3D models ({what})")
        for mid in ("model_1", "model_2", "model_3"):
            check_stapes_line(rep, by_id[mid], corrected)
        rep.summary()

    rep.section("definiteness of the corrected matrices (symmetric part)")
    check_definiteness(rep, models)

    rep.section("umbo-to-ground elements implied by row q4 (information, no pass/fail)")
    for corrected, what in ((False, "as printed"), (True, "with corrections")):
        print(f"  -- {what}")
        for m in models:
            report_umbo_ground(m, corrected)

    if text_path:
        rep.section(f"transcription against the thesis text {text_path}")
        check_against_text(rep, models, text_path)

    print(f"\n{'FAIL' if rep.failures else 'PASS'}: {rep.failures} problem(s) after corrections")
    return 1 if rep.failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
