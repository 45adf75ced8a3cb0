#!/usr/bin/env python3
"""The hidden-effect suite on measured data: hide an effect in a measured gyro record, run explain blind.

For each record/axis stretch: `driftlab explain` on the untouched stretch (its own causes), and on the
stretch passed through `driftsim inject` with nothing added (z = 0: a zero-amplitude sinusoid), whose causes
must be the untouched ones, name for name and parameter for parameter (inject and explain are
deterministic). Then for each effect kind, size z and seed: `driftsim inject` adds the component (sized as
the lift z of D^N over the untouched stretch's own D^N, explain/effect_size.hpp), `driftlab explain` runs
blind, and the case is scored on the difference to the untouched stretch's causes, as in
docs/validation-measured.md. Prints a markdown table (detection vs z per kind) and writes
every case's outcome as JSON lines (--cases).

Python 3 standard library only. Example (the development table of docs/validation-measured.md):
  scripts/measured-hidden.py --records imu1:x,imu1:y --sizes 30,300 --seeds 1 --jobs 2
"""
import argparse
import gzip
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from concurrent.futures import ThreadPoolExecutor

KINDS = ["ramp", "white_angle", "gm_rate", "bias_instability", "rrw", "sinusoid", "bias_step"]
RATE_HZ = 100.0
DEG = math.pi / 180.0  # the ADIS16405 columns are in deg/s; explain's JSON is SI


def uniform01(state):
    """splitmix64 step (as tests/explain/hidden_effect.hpp): returns (u in [0, 1), new state)."""
    m = (1 << 64) - 1
    state = (state + 0x9E3779B97F4A7C15) & m
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & m
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & m
    z ^= z >> 31
    return (z >> 11) * (1.0 / 9007199254740992.0), state


def case_seed(offset, kind, s, z):
    """The suite's case seed: offset + 1000 kind + 10 s + floor(7 ln z)."""
    return offset + 1000 * KINDS.index(kind) + 10 * s + int(math.floor(7.0 * math.log(z)))


def shape_of(kind, seed, duration_s):
    """The shape parameter and sign drawn from the seed, ranges as the synthetic suite (validation.md)."""
    u, st = uniform01(seed)
    sign = 1.0
    if kind == "gm_rate":
        shape = ("beta", 20.0 / duration_s * 10.0 ** u)  # beta T 20..200
    elif kind == "sinusoid":
        shape = ("f", 0.05 * 100.0 ** u)  # 0.05..5 Hz
    elif kind == "bias_step":
        shape = ("at", duration_s * (0.25 + 0.5 * u))  # 25..75 % of T
        u2, _ = uniform01(st)
        sign = -1.0 if u2 < 0.5 else 1.0
    else:
        shape = None
    return shape, sign


def cut_stretch(data_dir, rec, axis, start, n, path):
    """Samples [start, start + n) of gyro_<axis>_dps of adis16405_<rec>.csv.gz into a one-column CSV."""
    src = os.path.join(data_dir, "imudata-adis16405", "adis16405_%s.csv.gz" % rec)
    col = "gyro_%s_dps" % axis
    with gzip.open(src, "rt") as f:
        header = f.readline().strip().split(",")
        i = header.index(col)
        out = [col]
        for k, line in enumerate(f):
            if k < start:
                continue
            if k >= start + n:
                break
            out.append(line.split(",")[i].strip())
    if len(out) - 1 != n:
        raise SystemExit("%s: only %d samples from %d" % (src, len(out) - 1, start))
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def run_explain(args, path, column):
    cmd = [args.driftlab, "explain", path, "--column", column, "--rate", str(RATE_HZ), "--json", "--max-causes", str(args.max_causes),
           "--runs", str(args.runs), "--threads", "1"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 3, 4):
        raise SystemExit("explain failed on %s: %s" % (path, p.stderr.strip()))
    return json.loads(p.stdout)


def inject(args, src, dst, kind, z, seed, duration_s):
    """Adds KIND sized by z (z = 0: nothing, a sinusoid of zero amplitude) and returns its SI parameters."""
    if z == 0:
        cmd = [args.driftsim, "inject", src, "--rate", str(RATE_HZ), "--add", "sinusoid:A=0,f=1", "--out", dst]
    else:
        shape, sign = shape_of(kind, seed, duration_s)
        spec = kind + (":%s=%r" % shape if shape else "")
        cmd = [args.driftsim, "inject", src, "--rate", str(RATE_HZ), "--add", spec, "--z", repr(z), "--seed", str(seed),
               "--out", dst]
        if sign < 0:
            cmd.append("--negative")
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit("inject failed: %s\n%s" % (" ".join(cmd), p.stderr.strip()))
    with open(dst) as f:
        f.readline()
        added = f.readline()  # "# added: KIND P=V UNIT P=V UNIT"
    words = added.split()[3:]
    params = {}
    for k in range(0, len(words), 2):
        name, value = words[k].split("=")
        unit = words[k + 1]
        v = float(value)
        params[name] = v * DEG if "deg" in unit else v  # to SI (explain's JSON)
    return params


AMP = {"ramp": "a2", "white_angle": "q", "gm_rate": "sigma", "bias_instability": "B", "rrw": "K", "sinusoid": "A",
       "bias_step": "size"}


def within2(a, b):
    return b != 0 and 0.5 <= abs(a) / abs(b) <= 2.0


def score(kind, truth, duration_s, base, res):
    """(named, params_ok, gain_ok, note). Named: a cause of this kind beyond the untouched record's causes;
    for a kind the untouched record already names (gm_rate, bias_instability, sinusoid, rrw), the cause must
    carry the added component's parameters: gm_rate beta and sinusoid f are the added one's (their shapes differ
    from the record's), a flicker or random-walk amplitude is the root sum of squares of the two."""
    base_causes = {c["component"]: c["params"] for c in base["causes"]}
    causes = [c for c in res["causes"] if c["component"] == kind]
    if not causes:
        return False, False, False, "not named"
    p = causes[0]["params"]
    amp = truth[AMP[kind]]
    if kind in ("bias_instability", "rrw") and kind in base_causes:
        amp = math.hypot(amp, base_causes[kind][AMP[kind]])
    ok = within2(p[AMP[kind]], amp)
    if kind == "gm_rate":
        ok = ok and within2(p["beta"], truth["beta"])
    if kind == "sinusoid":
        ok = ok and abs(p["f"] - truth["f"]) <= 0.1 * truth["f"]
    if kind == "bias_step":
        ok = ok and abs(p["at"] - truth["at"]) <= 0.05 * duration_s and p["size"] * truth["size"] > 0
    named = True
    if kind in base_causes and not ok:
        named = False  # the record's own cause of this kind, not the added one
    g = res["gain"]
    gain_ok = g["holdout_error_extended"] < g["holdout_error_baseline"]
    return named, ok, gain_ok, "p " + " ".join("%s=%.4g" % kv for kv in p.items())


def cause_list(res):
    """The causes as (component, sorted parameters): what "the same causes" compares."""
    return [(c["component"], sorted(c["params"].items())) for c in res["causes"]]


def print_controls(controls):
    """Per stretch: the untouched causes, whether nothing injected (z = 0) gives the same list, and bias_step."""
    print("| record axis | samples | causes of the untouched stretch | z = 0 same causes |")
    print("|---|---|---|---|")
    for c in controls:
        print("| %s %s | %d..%d | %s | %s |" % (c["record"], c["axis"], c["start"], c["start"] + c["samples"] - 1,
              ", ".join(c["base_causes"]), "yes" if c["unchanged"] else "**no**"))
    same = sum(c["unchanged"] for c in controls)
    steps = sum("bias_step" in c["base_causes"] for c in controls)
    print("\nUntouched causes unchanged with nothing injected: %d/%d; untouched stretches naming bias_step: %d/%d"
          % (same, len(controls), steps, len(controls)))


def print_table(results, kinds, sizes):
    """Correct / cases per kind and size, the untouched causes kept, and an all-kinds row."""
    print("| added component | " + " | ".join("z = %g" % z for z in sizes) + " | untouched causes kept |")
    print("|---|" + "---|" * len(sizes) + "---|")
    for kind in kinds + ["**all kinds**"]:
        row = [r for r in results if r["kind"] == kind or kind == "**all kinds**"]
        cells = []
        for z in sizes:
            cell = [r for r in row if r["z"] == z]
            cells.append("%d/%d" % (sum(r["correct"] for r in cell), len(cell)))
        print("| %s | %s | %d/%d |" % (kind, " | ".join(cells), sum(r["base_kept"] for r in row), len(row)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    here = os.path.dirname(os.path.abspath(__file__))
    build = os.path.join(here, "..", "build", "host", "host-sim")
    ap.add_argument("--driftsim", default=os.path.join(build, "driftsim"))
    ap.add_argument("--driftlab", default=os.path.join(build, "driftlab"))
    ap.add_argument("--data", default=os.environ.get("DRIFTWATCH_DATA", os.path.join(here, "..", "..", "shared", "data")))
    ap.add_argument("--records", default="imu1:x,imu1:y", help="REC:AXIS list, e.g. imu2:z,imu3:x")
    ap.add_argument("--stretch", type=int, default=32768, help="samples per stretch (default 32768 = 327.68 s)")
    ap.add_argument("--stretch-index", type=int, default=0, help="which stretch: samples [i S, (i + 1) S)")
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--sizes", default="30,300")
    ap.add_argument("--seeds", type=int, default=1, help="seeds per cell (s = 0..S-1)")
    ap.add_argument("--seed-offset", type=int, default=0)
    ap.add_argument("--runs", type=int, default=30, help="explain --runs (Monte Carlo runs per band)")
    ap.add_argument("--max-causes", type=int, default=4)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--cases", default="", help="append every case as a JSON line to this file")
    ap.add_argument("--tabulate", nargs="*", default=None, metavar="CASES",
                    help="only print the table of earlier --cases files (no runs)")
    args = ap.parse_args()
    kinds = args.kinds.split(",")
    sizes = [float(z) for z in args.sizes.split(",")]
    if args.tabulate is not None:
        rows, seen = [], set()
        for line in (line for path in args.tabulate for line in open(path) if line.strip()):
            r = json.loads(line)
            key = (r["record"], r["axis"], r["start"], r.get("control", False), r.get("kind"), r.get("z"), r.get("seed"))
            if key not in seen:  # the same case from two runs (explain is deterministic): counted once
                seen.add(key)
                rows.append(r)
        controls = [r for r in rows if r.get("control")]
        results = [r for r in rows if not r.get("control")]
        if controls:
            print_controls(controls)
            print()
        print_table(results, kinds, sorted({r["z"] for r in results}))
        return
    recs = [r.split(":") for r in args.records.split(",")]
    tmp = tempfile.mkdtemp(prefix="measured-hidden-")
    duration = args.stretch / RATE_HZ
    start = args.stretch_index * args.stretch

    stretches = {}
    for rec, axis in recs:
        path = os.path.join(tmp, "%s_%s.csv" % (rec, axis))
        cut_stretch(args.data, rec, axis, start, args.stretch, path)
        stretches[(rec, axis)] = path
    def untouched(key):
        """explain on the untouched stretch, and on it with nothing injected (z = 0)."""
        rec, axis = key
        path = stretches[key]
        col = "gyro_%s_dps" % axis
        base = run_explain(args, path, col)
        dst = os.path.join(tmp, "%s_%s_zero.csv" % key)
        inject(args, path, dst, None, 0, 0, duration)
        zero = run_explain(args, dst, col)
        os.remove(dst)
        return base, {"control": True, "record": rec, "axis": axis, "start": start, "samples": args.stretch,
                      "base_causes": [c["component"] for c in base["causes"]], "base": cause_list(base),
                      "zero": cause_list(zero), "unchanged": cause_list(zero) == cause_list(base)}

    with ThreadPoolExecutor(args.jobs) as ex:
        pairs = dict(zip(stretches, ex.map(untouched, stretches)))
    bases = {k: v[0] for k, v in pairs.items()}
    controls = [v[1] for v in pairs.values()]

    # Sizes in the order given: a run stopped early has whole sizes done (every case goes to --cases when
    # it completes).
    jobs = []
    for z in sizes:
        for (rec, axis), path in stretches.items():
            for kind in kinds:
                for s in range(args.seeds):
                    jobs.append((rec, axis, path, kind, z, case_seed(args.seed_offset, kind, s, z)))
    lock = threading.Lock()

    def record(rows):
        if args.cases:
            with lock, open(args.cases, "a") as f:
                for r in rows:
                    f.write(json.dumps(r) + "\n")

    record(controls)

    def one(job):
        rec, axis, path, kind, z, seed = job
        dst = os.path.join(tmp, "%s_%s_%s_%g_%d.csv" % (rec, axis, kind, z, seed))
        truth = inject(args, path, dst, kind, z, seed, duration)
        res = run_explain(args, dst, "gyro_%s_dps" % axis)
        os.remove(dst)
        base = bases[(rec, axis)]
        named, ok, gain_ok, note = score(kind, truth, duration, base, res)
        base_names = [c["component"] for c in base["causes"]]
        names = [c["component"] for c in res["causes"]]
        kept = [c for c in base_names if c in names]
        row = {"record": rec, "axis": axis, "start": start, "samples": args.stretch, "kind": kind, "z": z,
               "seed": seed, "truth": truth, "causes": names, "base_causes": base_names, "named": named,
               "params_ok": ok, "gain_ok": gain_ok, "correct": named and ok and gain_ok,
               "base_kept": len(kept) == len(base_names), "note": note}
        record([row])
        return row

    with ThreadPoolExecutor(args.jobs) as ex:
        results = list(ex.map(one, jobs))
    shutil.rmtree(tmp)

    print("Untouched stretches (samples %d..%d, %g s), causes named by explain:" % (start, start + args.stretch - 1, duration))
    for (rec, axis), b in bases.items():
        print("- %s %s: %s" % (rec, axis, ", ".join(
            "%s (%s)" % (c["component"], ", ".join("%s %.3g" % kv for kv in c["params"].items())) for c in b["causes"])))
    print()
    print_controls(controls)
    print()
    print_table(results, kinds, sizes)
    print()
    print("Cases (named / parameters / gain, causes named):")
    for r in results:
        print("- %s %s %s z=%g seed %d: %s/%s/%s [%s] %s" % (r["record"], r["axis"], r["kind"], r["z"], r["seed"],
              "named" if r["named"] else "-", "ok" if r["params_ok"] else "-", "gain" if r["gain_ok"] else "-",
              ", ".join(r["causes"]), r["note"]))


if __name__ == "__main__":
    main()
