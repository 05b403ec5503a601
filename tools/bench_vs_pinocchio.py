#!/usr/bin/env python3
"""Time detumble and Pinocchio side by side, in one invocation, on the same URDF (free base).

Runs, one after the other (never concurrently, so they do not compete for the CPU):
  (a) detumble: `cargo build --release -p detumble --example timings`, then
      `cargo run --release -p detumble --example timings -- URDF --samples=NS --batches=B`
      (warm loop over NS distinct seeded random states per batch; median/min over batches of
      thread-CPU and wall ns per call);
  (b) Pinocchio through its Python API (`pin` 4.1), same URDF, same kind of random states
      (NS distinct states cycled per batch, gravity zeroed): pin.forwardKinematics(q, v),
      pin.rnea, pin.crba, pin.aba, and as forward-dynamics counterpart crba + nonLinearEffects
      + pin.cholesky.decompose + pin.cholesky.solve (4 Python calls) and computeMinverse.
      Every Python call adds about 1.5 to 4 us of binding overhead: these numbers are an upper
      bound on Pinocchio's own cost, not a like-for-like comparison;
  (c) if a compiled C++ Pinocchio benchmark (bench_pinocchio.cpp from the anchors, built by
      their bench/build_pinocchio.sh) exists in $ANCHORS_OUT or ~/.cache/detumble-anchors/bin
      (bench_pin_native, bench_pin_inst, bench_pin_hdr), it runs it on the same URDF
      (bench_pin_native reads a model text archive, written here from the URDF by Pinocchio's
      Python API) and parses its output.

Then prints a table (thread-CPU median ns per call by default, `--metric wall` for wall) with
detumble/Pinocchio ratios (< 1: detumble faster), and the reference C++ numbers recorded
earlier in the anchors' timings file, labelled as such: they were not measured by this run.

Usage (any python; it re-runs itself with the anchors' venv python when `pinocchio` is missing):
  python tools/bench_vs_pinocchio.py [--urdf models/dual_arm.urdf] [--samples 1000]
      [--batches 200] [--py-batches 40] [--cpp auto|skip] [--cpp-batches 200] [--json-out F]
      [--rounds N]   (then N rounds of detumble and the first C++ benchmark, alternating: each
                      call's ratio within a round, median and range)
"""
import argparse, glob, json, os, platform, re, statistics, subprocess, sys, tempfile, time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENV_CANDIDATES = [os.environ.get("ANCHORS_VENV", ""), os.path.expanduser("~/.cache/detumble-venv"),
                   os.path.expanduser("~/.cache/detumble-anchors/venv")]

try:
    import numpy as np
    import pinocchio as pin
except ImportError:
    for venv in VENV_CANDIDATES:
        py = os.path.join(venv, "bin", "python") if venv else ""
        if py and os.path.exists(py) and os.path.realpath(venv) != os.path.realpath(sys.prefix):
            os.execv(py, [py, os.path.abspath(__file__)] + sys.argv[1:])
    sys.exit("bench_vs_pinocchio: `pinocchio` (PyPI `pin`) not importable; set ANCHORS_VENV to a venv that has it")

# call key -> (label, detumble call name, Pinocchio C++ row names, Python row names)
CALLS = [
    ("fk", "forwardKinematics(q,v)", "forward_kinematics_qv", ["forwardKinematics(q,v)"], ["forwardKinematics(q,v)"]),
    ("rnea", "RNEA(q,v,a)", "rnea", ["rnea(q,v,a)"], ["rnea"]),
    ("crba", "CRBA(q)", "crba", ["crba(q) LOCAL", "crba(q) WORLD"], ["crba"]),
    # Pinocchio's crba fills the upper triangle only (its documented contract); detumble's crba
    # above also mirrors it, crba_upper does not: the like-for-like pair
    ("crba_upper", "CRBA(q) upper triangle", "crba_upper", ["crba(q) LOCAL", "crba(q) WORLD"], ["crba"]),
    ("aba", "ABA(q,v,tau)", "aba", ["aba(q,v,tau) LOCAL", "aba(q,v,tau) WORLD"], ["aba"]),
    ("fd", "CRBA+Cholesky FD", "forward_dynamics_crba", ["FD chol: crba+nle+cholesky decompose+solve"],
     ["FD chol (4 py calls)"]),
]
# Headline of the anchors' README (pin_native, thread-CPU, best min of 3 runs x 200 batches).
RECORDED_HEADLINE = {"rnea": "4.3 us", "crba": "3.1 us", "aba": "8.0-9.7 us", "fd": "11.0 us"}


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def find_anchors(explicit):
    for d in [explicit, os.environ.get("ANCHORS_DIR"), os.path.join(ROOT, "shared", "anchors"),
              os.path.join(os.path.dirname(ROOT), "shared", "anchors"), "/work/shared/anchors"]:
        if d and os.path.isdir(d):
            return d
    return None


# ---------------------------------------------------------------- (a) detumble
def run_detumble(urdf, ns, batches):
    cargo = ["cargo"]
    subprocess.run(cargo + ["build", "--release", "-p", "detumble", "--example", "timings"], cwd=ROOT, check=True)
    cmd = cargo + ["run", "--release", "-q", "-p", "detumble", "--example", "timings", "--",
                   urdf, f"--samples={ns}", f"--batches={batches}"]
    log("+ " + " ".join(cmd))
    out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    res, meta, check = {}, None, None
    for line in out.splitlines():
        line = line.strip()
        if not line.startswith("{"):
            continue
        o = json.loads(line)
        if "model" in o:
            meta = o
        elif "call" in o:
            res[o["call"]] = {"cpu_med": o["cpu_med_ns"], "cpu_min": o["cpu_min_ns"],
                              "wall_med": o["wall_med_ns"], "wall_min": o["wall_min_ns"]}
        elif "check" in o:
            check = o["value"]
    return {"cmd": " ".join(cmd), "meta": meta, "rows": res, "check": check}


# ---------------------------------------------------------------- (b) Pinocchio, Python API
def pin_model(urdf):
    model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    model.gravity = pin.Motion.Zero()  # orbital free fall: Pinocchio's default is -9.81 z
    model.lowerPositionLimit[:3] = -1.0  # bounded free-flyer translation, as bench_pinocchio.cpp
    model.upperPositionLimit[:3] = 1.0
    return model


def run_python(urdf, ns, batches):
    model = pin_model(urdf)
    data = model.createData()
    np.random.seed(42)
    if hasattr(pin, "seed"):
        pin.seed(42)  # randomConfiguration's generator
    qs = [pin.randomConfiguration(model) for _ in range(ns)]
    vs = [np.random.uniform(-1, 1, model.nv) for _ in range(ns)]
    as_ = [np.random.uniform(-1, 1, model.nv) for _ in range(ns)]
    taus = [10 * np.random.uniform(-1, 1, model.nv) for _ in range(ns)]
    W = pin.Convention.WORLD
    chol = pin.cholesky

    def fd_chol(i):
        pin.crba(model, data, qs[i], W)
        nle = pin.nonLinearEffects(model, data, qs[i], vs[i])
        chol.decompose(model, data)
        return chol.solve(model, data, taus[i] - nle)

    # sanity: the FD counterparts agree with ABA
    a_aba = pin.aba(model, data, qs[0], vs[0], taus[0]).copy()
    err = np.abs(fd_chol(0) - a_aba).max()
    funcs = [
        ("forwardKinematics(q,v)", lambda i: pin.forwardKinematics(model, data, qs[i], vs[i])),
        ("rnea", lambda i: pin.rnea(model, data, qs[i], vs[i], as_[i])),
        ("crba", lambda i: pin.crba(model, data, qs[i])),
        ("aba", lambda i: pin.aba(model, data, qs[i], vs[i], taus[i])),
        ("FD chol (4 py calls)", fd_chol),
        ("computeMinverse", lambda i: pin.computeMinverse(model, data, qs[i])),
        ("overhead probe: pin.neutral(model)", lambda i: pin.neutral(model)),
    ]
    rows = {}
    for name, f in funcs:
        for i in range(ns):  # warm-up pass
            f(i)
        w, c = [], []
        for _ in range(batches):
            c0 = time.thread_time_ns(); t0 = time.perf_counter_ns()
            for i in range(ns):
                f(i)
            t1 = time.perf_counter_ns(); c1 = time.thread_time_ns()
            w.append((t1 - t0) / ns); c.append((c1 - c0) / ns)
        rows[name] = {"cpu_med": statistics.median(c), "cpu_min": min(c),
                      "wall_med": statistics.median(w), "wall_min": min(w)}
        log(f"  python {name:<44} cpu med {rows[name]['cpu_med']:8.0f} ns")
    return {"version": pin.__version__, "nq": model.nq, "nv": model.nv, "rows": rows, "check": float(err)}


# ---------------------------------------------------------------- (c) Pinocchio, compiled C++
def cpp_binaries(explicit):
    dirs = [d for d in [os.environ.get("ANCHORS_OUT"), os.path.expanduser("~/.cache/detumble-anchors/bin")] if d]
    found = []
    for path in explicit or []:
        found.append(path)
    if not explicit:
        for d in dirs:
            for name in ["bench_pin_native", "bench_pin_inst", "bench_pin_hdr"]:
                p = os.path.join(d, name)
                if os.access(p, os.X_OK) and not any(os.path.basename(f) == name for f in found):
                    found.append(p)
    return found


ROW_RE = re.compile(r"^(.*?)\s+(\d+)\s+(\d+)\s+(\d+)\s+\|\s+(\d+)\s+(\d+)\s*$")


def run_cpp(binary, urdf, batches, tmp):
    name = os.path.basename(binary)
    if "native" in name:  # header-only -march=native build: model from a text archive, no .so ABI
        txt = os.path.join(tmp, "model.txt")
        pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer()).saveToText(txt)
        cmd = [binary, "text", txt, f"--batches={batches}"]
    else:
        cmd = [binary, "urdf", urdf, f"--batches={batches}"]
    log("+ " + " ".join(cmd))
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        log(f"  {name} failed (rc {p.returncode}): {p.stderr.strip()[-500:]}")
        return None
    rows, header = {}, ""
    for line in p.stdout.splitlines():
        if line.startswith("pinocchio "):
            header = line.strip()
        m = ROW_RE.match(line)
        if m:
            rows[m.group(1).strip()] = {"wall_med": float(m.group(2)), "wall_min": float(m.group(3)),
                                        "cpu_med": float(m.group(5)), "cpu_min": float(m.group(6))}
        if line.startswith("check"):
            header += "  " + line.strip()
    return {"binary": binary, "cmd": " ".join(cmd), "header": header, "rows": rows}


# ---------------------------------------------------------------- recorded reference numbers
def recorded(anchors):
    """pin_native / pin_inst rows of the anchors' timings file: best min and medians of runs."""
    out = {}
    if not anchors:
        return out, None
    files = sorted(glob.glob(os.path.join(anchors, "timings-*.md")))
    if not files:
        return out, None
    for line in open(files[-1]):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 5 or cells[0] not in ("pin_native", "pin_inst"):
            continue
        try:
            meds = [float(x) for x in cells[3].split("/")]
            out[(cells[0], cells[1])] = {"cpu_min": float(cells[2]), "cpu_med_runs": meds,
                                         "wall_med_runs": [float(x) for x in cells[4].split("/")]}
        except ValueError:
            pass
    return out, files[-1]


# ---------------------------------------------------------------- report
def fmt(x):
    return "-" if x is None else f"{x:,.0f}"


def ratio(a, b):
    return "-" if a is None or b is None or b == 0 else f"{a / b:.2f}"


def best_row(rows, names, metric):
    """The fastest of the Pinocchio variants `names` (e.g. LOCAL/WORLD) that are present."""
    cands = [(rows[n][metric], n) for n in names if n in rows and rows[n].get(metric) is not None]
    return min(cands) if cands else (None, None)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--urdf", default=os.path.join(ROOT, "models", "dual_arm.urdf"))
    ap.add_argument("--samples", type=int, default=1000, help="distinct states per batch (all three)")
    ap.add_argument("--batches", type=int, default=200, help="detumble batches")
    ap.add_argument("--py-batches", type=int, default=40, help="Pinocchio-Python batches")
    ap.add_argument("--cpp", choices=["auto", "skip"], default="auto")
    ap.add_argument("--cpp-bin", action="append", help="C++ benchmark binary (repeatable; default: search)")
    ap.add_argument("--cpp-batches", type=int, default=200)
    ap.add_argument("--metric", choices=["cpu", "wall"], default="cpu")
    ap.add_argument("--anchors", help="anchors folder (default: $ANCHORS_DIR, else shared/anchors in or next to the repo)")
    ap.add_argument("--json-out", help="write all raw results here")
    ap.add_argument("--rounds", type=int, default=0,
                    help="also run detumble and the first C++ benchmark alternately this many times and report "
                         "each call's ratio per round (median and range): on a shared machine whose speed drifts "
                         "over minutes, a ratio taken within one round is the fair one")
    args = ap.parse_args()
    urdf = os.path.abspath(args.urdf)
    med, mn = f"{args.metric}_med", f"{args.metric}_min"
    cpu = "?"
    try:
        cpu = next(l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name"))
    except (OSError, StopIteration):
        pass

    log("== (a) detumble")
    det = run_detumble(urdf, args.samples, args.batches)
    log("== (b) Pinocchio, Python API")
    py = run_python(urdf, args.samples, args.py_batches)
    cpps = []
    if args.cpp == "auto":
        bins = cpp_binaries(args.cpp_bin)
        if not bins:
            log("== (c) no compiled C++ Pinocchio benchmark found (ANCHORS_OUT, ~/.cache/detumble-anchors/bin)")
        with tempfile.TemporaryDirectory() as tmp:
            for b in bins:
                log(f"== (c) Pinocchio C++: {b}")
                r = run_cpp(b, urdf, args.cpp_batches, tmp)
                if r:
                    cpps.append(r)

    print(f"\nmachine: {cpu}, {os.cpu_count()} CPUs, {platform.platform()}")
    print(f"model: {urdf}  detumble nq={det['meta']['nq']} nv={det['meta']['nv']} | "
          f"pinocchio {py['version']} nq={py['nq']} nv={py['nv']}; gravity zero")
    print(f"detumble:         {det['cmd']}  (NS={args.samples} x {args.batches} batches; "
          f"|aba - fd_crba|_inf = {det['check']:.1e})")
    print(f"pinocchio python: in-process, NS={args.samples} x {args.py_batches} batches; each call includes "
          f"~1.5-4 us of Python binding overhead (|FD - aba|_inf = {py['check']:.1e})")
    for c in cpps:
        print(f"pinocchio C++:    {c['cmd']}  ({c['header']})")
    print(f"\nmetric: {'thread-CPU' if args.metric == 'cpu' else 'wall'} ns per call, median over batches "
          "(min in parentheses); ratio = detumble / Pinocchio (< 1: detumble faster)")
    hdr = ["call", "detumble", "pin-Python", "det/py"]
    for c in cpps:
        short = os.path.basename(c["binary"]).replace("bench_", "")
        hdr += [f"{short} C++", f"det/{short}"]
    rows_out = []
    for key, label, dname, cnames, pnames in CALLS:
        d = det["rows"].get(dname, {})
        pv, pn = best_row(py["rows"], pnames[:1], med)
        r = [label, f"{fmt(d.get(med))} ({fmt(d.get(mn))})", fmt(pv), ratio(d.get(med), pv)]
        for c in cpps:
            cv, cn = best_row(c["rows"], cnames, med)
            tag = "" if cn is None or len(cnames) == 1 else " " + cn.split()[-1]
            r += [fmt(cv) + tag, ratio(d.get(med), cv)]
        rows_out.append(r)
    # Pinocchio's other FD building block (M^-1 by its ABA-like recursion, no bias forces)
    pv, _ = best_row(py["rows"], ["computeMinverse"], med)
    d = det["rows"].get("forward_dynamics_crba", {})
    extra = ["  FD vs computeMinverse(q)", "", fmt(pv), ratio(d.get(med), pv)]
    for c in cpps:
        cv, _ = best_row(c["rows"], ["computeMinverse(q)"], med)
        extra += [fmt(cv), ratio(d.get(med), cv)]
    rows_out.append(extra)
    probe = py["rows"].get("overhead probe: pin.neutral(model)", {}).get(med)
    widths = [max(len(str(x)) for x in col) for col in zip(hdr, *rows_out)]
    line = lambda cells: "| " + " | ".join(str(c).ljust(w) for c, w in zip(cells, widths)) + " |"
    print(line(hdr))
    print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    for r in rows_out:
        print(line(r))
    print(f"Python binding-overhead probe (pin.neutral(model), a near-empty call): {fmt(probe)} ns")
    if cpps:
        print("C++ crba/aba: the faster of Pinocchio's LOCAL and WORLD conventions (shown); "
              "FD: crba(WORLD) + nonLinearEffects + cholesky::decompose + solve")
    else:
        print("no C++ Pinocchio numbers in this run: the ratios above are against the Python API (overhead included)")

    rec, rec_file = recorded(find_anchors(args.anchors))
    print("\nREFERENCE, recorded earlier on this machine kind, NOT this run "
          f"({rec_file or 'anchors README headline'}):")
    print("  README headline, Pinocchio C++ thread-CPU best min: "
          + ", ".join(f"{k.upper() if k != 'fd' else 'CRBA+Cholesky'} {v}" for k, v in RECORDED_HEADLINE.items()))
    if rec and args.metric == "cpu":
        hdr2 = ["call", "recorded pin_native min / med", "recorded pin_inst min / med", "detumble min / med (this run)",
                "det med / native med"]
        rows2 = []
        for key, label, dname, cnames, _ in CALLS:
            d = det["rows"].get(dname, {})
            cells = [label]
            native_med = None
            for b in ("pin_native", "pin_inst"):
                best = None
                for cn in cnames:
                    r = rec.get((b, cn))
                    if r and (best is None or min(r["cpu_med_runs"]) < best[1]):
                        best = (r["cpu_min"], min(r["cpu_med_runs"]))
                cells.append("-" if best is None else f"{best[0]:,.0f} / {best[1]:,.0f}")
                if b == "pin_native" and best:
                    native_med = best[1]
            cells += [f"{fmt(d.get('cpu_min'))} / {fmt(d.get('cpu_med'))}", ratio(d.get("cpu_med"), native_med)]
            rows2.append(cells)
        widths = [max(len(str(x)) for x in col) for col in zip(hdr2, *rows2)]
        line = lambda cells: "| " + " | ".join(str(c).ljust(w) for c, w in zip(cells, widths)) + " |"
        print(line(hdr2))
        print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
        for r in rows2:
            print(line(r))
        print("  (recorded med = best of the 3 runs' medians; crba/aba = the faster of LOCAL/WORLD)")
    if args.rounds > 0 and cpps:
        rounds_report(args, urdf, cpps[0]["binary"], med)
    if args.json_out:
        json.dump({"machine": cpu, "urdf": urdf, "detumble": det, "python": py, "cpp": cpps,
                   "recorded": {f"{k[0]}|{k[1]}": v for k, v in rec.items()}}, open(args.json_out, "w"), indent=1)
        print(f"\nraw results: {args.json_out}")


def rounds_report(args, urdf, binary, med):
    """detumble and `binary` alternately, `args.rounds` times: each call's ratio within a round."""
    per_call = {key: [] for key, *_ in CALLS}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            log(f"== round {r + 1} of {args.rounds}")
            det = run_detumble(urdf, args.samples, args.batches)
            cpp = run_cpp(binary, urdf, args.cpp_batches, tmp)
            if not cpp:
                return
            for key, label, dname, cnames, _ in CALLS:
                d = det["rows"].get(dname, {}).get(med)
                cv, _ = best_row(cpp["rows"], cnames, med)
                if d is not None and cv:
                    per_call[key].append(d / cv)
    print(f"\nratio detumble / {os.path.basename(binary)} within each of {args.rounds} alternating rounds "
          f"({args.metric} medians; {args.batches} detumble and {args.cpp_batches} C++ batches a round):")
    for key, label, *_ in CALLS:
        x = sorted(per_call[key])
        if x:
            print(f"  {label:<26} median {statistics.median(x):.2f}  range {x[0]:.2f} to {x[-1]:.2f}  "
                  f"({', '.join(f'{v:.2f}' for v in per_call[key])})")


if __name__ == "__main__":
    main()
