#!/usr/bin/env python3
"""Write docs/measurements.md from decant's own JSON outputs.

The measurements document is generated: every number in it comes from one run of

    decant check stability --json
    decant report accuracy --json vessels/cube_30.json vessels/hemisphere_r5.json
    decant bench --json

(run one after the other, from the repository root), or from their saved JSON. The prose that
explains the method lives in this script; where it quotes a figure, the figure is computed from
the JSON. Nothing here needs more than the Python standard library.

    python3 docs/measurements.py                       # run the three (target/release/decant)
    python3 docs/measurements.py --decant PATH         # another binary
    python3 docs/measurements.py --save DIR            # also keep the JSON (and meta.json)
    python3 docs/measurements.py --from DIR            # render saved JSON, run nothing
    python3 docs/measurements.py --quick --out /tmp/m.md   # a smoke test (not a measurement)

`--plot` also passes `--plot docs/accuracy.svg` to `report accuracy`, so that the picture is
drawn from the same run as the tables. Run it on a quiet machine (`nice` does not help the
measurements; other load does hurt them): `decant bench` takes minutes.
"""

import argparse
import datetime
import json
import math
import os
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOC = os.path.join("docs", "measurements.md")
PLOT = os.path.join("docs", "accuracy.svg")
ACCURACY_VESSELS = ["vessels/cube_30.json", "vessels/hemisphere_r5.json"]
# name: (file, decant arguments, exit codes that still carry the JSON)
RUNS = {
    # exit 1: a case failed (the table says which).
    "stability": ("stability.json", ["check", "stability", "--json"], (0, 1)),
    # exit 1: a sample exceeded a table's stated bound (`exceeded` counts them).
    "accuracy": ("accuracy.json", ["report", "accuracy", "--json", *ACCURACY_VESSELS], (0, 1)),
    "bench": ("bench.json", ["bench", "--json"], (0,)),
}
# How the prose names the paper's vessels.
NAMES = {"cube_30": "cube", "hemisphere_r5": "hemisphere"}
# `decant bench` runs each session this many times (5, or 1 with --quick: src/cli/bench.rs).
BENCH_REPS, BENCH_REPS_QUICK = 5, 1


# --- running -------------------------------------------------------------------------------


def command_line(name, quick, plot):
    args = list(RUNS[name][1])
    if quick:
        args.append("--quick")
    if name == "accuracy" and plot:
        args += ["--plot", PLOT]
    return args


def git(*args):
    try:
        out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True)
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def machine():
    cpu = None
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    nproc = None
    try:
        nproc = int(subprocess.run(["nproc"], capture_output=True, text=True, check=True).stdout)
    except (OSError, ValueError, subprocess.CalledProcessError):
        nproc = os.cpu_count()
    return {"nproc": nproc, "cpu": cpu}


def loadavg():
    """The 1-minute load average: what else ran on the machine."""
    try:
        with open("/proc/loadavg") as fh:
            return float(fh.read().split()[0])
    except (OSError, ValueError, IndexError):
        return None


def run_all(decant, quick, plot):
    """Run the three commands in turn; their JSON, and what describes the run."""
    meta = {
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "commit": git("rev-parse", "--short", "HEAD"),
        # Uncommitted changes to what the binary is built from, when the run started.
        "dirty": bool(git("status", "--porcelain", "--", "src", "Cargo.toml", "Cargo.lock")),
        "quick": quick,
        "plot": plot,
        "seconds": {},
        "commands": {},
        "load": {},
        "binary_time": datetime.datetime.fromtimestamp(os.path.getmtime(decant), datetime.timezone.utc)
        .strftime("%Y-%m-%d %H:%M UTC"),
        **machine(),
    }
    data = {}
    for name, (_, _, ok_codes) in RUNS.items():
        args = command_line(name, quick, plot)
        meta["commands"][name] = "decant " + " ".join(args)
        print(f"measurements.py: running {meta['commands'][name]} ...", file=sys.stderr, flush=True)
        load_before, start = loadavg(), time.monotonic()
        proc = subprocess.run([decant, *args], cwd=ROOT, stdout=subprocess.PIPE)
        meta["seconds"][name] = time.monotonic() - start
        meta["load"][name] = [load_before, loadavg()]
        if proc.returncode not in ok_codes:
            sys.exit(f"measurements.py: `{meta['commands'][name]}` exited with {proc.returncode}")
        try:
            data[name] = json.loads(proc.stdout)
        except json.JSONDecodeError as e:
            sys.exit(f"measurements.py: `{meta['commands'][name]}` printed no JSON ({e})")
        print(f"measurements.py: {name} took {meta['seconds'][name]:.1f} s", file=sys.stderr, flush=True)
    return data, meta


def load_saved(folder):
    data = {}
    for name, (file, _, _) in RUNS.items():
        with open(os.path.join(folder, file)) as f:
            data[name] = json.load(f)
    try:
        with open(os.path.join(folder, "meta.json")) as f:
            meta = json.load(f)
    except FileNotFoundError:
        # JSON saved by hand: say what is known about it.
        mtime = max(os.path.getmtime(os.path.join(folder, RUNS[n][0])) for n in RUNS)
        meta = {
            "date": datetime.datetime.fromtimestamp(mtime, datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
            + " (the files' time)",
            "commit": None,
            "dirty": False,
            "quick": data["bench"].get("effort", {}).get("calls", 2000) < 2000,
            "plot": False,
            "seconds": {},
            "commands": {},
            "nproc": None,
            "cpu": None,
        }
    return data, meta


def save(folder, data, meta):
    os.makedirs(folder, exist_ok=True)
    for name, (file, _, _) in RUNS.items():
        with open(os.path.join(folder, file), "w") as f:
            json.dump(data[name], f, ensure_ascii=False)
            f.write("\n")
    with open(os.path.join(folder, "meta.json"), "w") as f:
        json.dump(meta, f, indent=1, ensure_ascii=False)
        f.write("\n")


# --- formatting (as decant's own tables print them) -------------------------------------------


def missing(x):
    return x is None or (isinstance(x, float) and math.isnan(x))


def f(x, digits=0):
    """Fixed point, like Rust's `{:.N}`; a dash where there is no value."""
    return "—" if missing(x) else f"{x:.{digits}f}"


def e(x, digits=1):
    """Scientific, like Rust's `{:.Ne}` (1.5e-3, 0.0e0); a dash where there is no value."""
    if missing(x):
        return "—"
    mantissa, exponent = f"{x:.{digits}e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def pct(x, digits=0):
    return "—" if missing(x) else f"{100.0 * x:.{digits}f}%"


def human_bytes(b):
    if not b:
        return "—"
    if b < 1 << 20:
        return f"{b / 1024:.0f} KiB"
    return f"{b / (1 << 20):.1f} MiB"


def grouped(n):
    """An integer with thin spaces between thousands, as the prose writes them (8 190)."""
    return f"{int(round(n)):,}".replace(",", "\u2009")


def span(values, fmt):
    """`a–b` over the values as formatted (one value when they agree)."""
    values = [v for v in values if not missing(v)]
    if not values:
        return "—"
    lo, hi = fmt(min(values)), fmt(max(values))
    return lo if lo == hi else f"{lo}–{hi}"


def aim(ok):
    """Whether this run met an aim the prose states."""
    return "met" if ok else "**not met in this run**"


def runs(n):
    return f"{n} run" if n == 1 else f"{n} runs"


def span_pct(values, digits=0):
    """`a–b%` over fractions."""
    return span([100.0 * v for v in values if not missing(v)], lambda x: f(x, digits)) + "%"


def cell(x):
    return str(x).replace("|", "\\|").replace("\n", " ")


def table(header, align, rows):
    """A markdown table; `align` is one of 'l' or 'r' per column."""
    assert len(header) == len(align), (header, align)
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" if a == "l" else "---:" for a in align) + "|"]
    for row in rows:
        assert len(row) == len(header), (header, row)
        lines.append("| " + " | ".join(cell(c) for c in row) + " |")
    return "\n".join(lines)


def para(text):
    """Prose: a triple-quoted block with its indentation and line breaks folded."""
    return " ".join(text.split())


# --- the document ----------------------------------------------------------------------------


class Doc:
    def __init__(self):
        self.parts = []
        self.skipped = []

    def add(self, *blocks):
        self.parts.extend(b for b in blocks if b)

    def section(self, title, render, *args):
        """Render one part; a change of the JSON's shape drops that part, and says so."""
        try:
            blocks = render(*args)
        except (KeyError, IndexError, TypeError, ValueError, ZeroDivisionError, StopIteration) as err:
            self.skipped.append(title)
            print(f"measurements.py: left out {title!r}: {type(err).__name__} {err}", file=sys.stderr)
            self.add(f"*({title}: not generated, the JSON lacks what it needs: `{type(err).__name__} {err}`.)*")
            return
        self.add(*blocks)

    def text(self):
        return "\n\n".join(self.parts).rstrip() + "\n"


def header(meta, paths):
    machine_text = f"{meta['nproc']} cores" if meta.get("nproc") else "an unrecorded machine"
    if meta.get("cpu"):
        machine_text += f", {meta['cpu']}"
    commit = f"commit `{meta['commit']}`" if meta.get("commit") else "an unrecorded commit"
    if meta.get("dirty"):
        commit += " (with uncommitted changes under src/ when it ran)"
    if meta.get("binary_time"):
        commit += f", the binary's file dated {meta['binary_time']}"
    blocks = [
        "# decant: measurements",
        "<!-- Generated by docs/measurements.py from decant's JSON: edit the script, not this file. -->",
        para(f"""This file is generated by `python3 docs/measurements.py`: the numerical-stability
        suite, speed, and the look-up tables' error against run time, every figure taken from the
        JSON of the three commands below, run one after the other on {meta['date']} on
        {machine_text}, with decant at {commit}."""),
    ]
    if meta.get("quick"):
        blocks.append("**These are `--quick` runs: a smoke test of the script, not a measurement.**")
    rows = [[f"`{meta['commands'].get(n, 'decant ' + ' '.join(command_line(n, meta.get('quick'), False)))}`",
             RUNS[n][0], f(meta["seconds"].get(n), 1)] for n in RUNS]
    head, align = ["command", "saved as", "wall s"], ["l", "l", "r"]
    load = meta.get("load") or {}
    if load:
        # What else ran: a load above the cores' count while measuring makes the figures slower.
        head.append("load average before → after")
        align.append("r")
        for row, n in zip(rows, RUNS):
            row.append(" → ".join(f(x, 2) for x in load.get(n, [None, None])))
    blocks.append(table(head, align, rows))
    blocks.append(para("""To regenerate, from the repository root with a release build:
        `python3 docs/measurements.py` (`--decant PATH` for another binary, `--save DIR` to keep
        the JSON, `--from DIR` to render saved JSON without running anything, `--plot` to redraw
        docs/accuracy.svg in the same run). Figures move from run to run, and on a machine with
        few cores more than the ratios suggest: compare runs, not single numbers."""))
    return blocks


# --- stability -------------------------------------------------------------------------------


def stability(st, meta):
    cases = st["cases"]
    by = {c["name"]: c for c in cases}
    held = sum(sum(1 for k in c["checks"] if k["pass"]) for c in cases)
    checks = sum(len(c["checks"]) for c in cases)
    passed = sum(1 for c in cases if c["pass"])
    wall = meta["seconds"].get("stability")
    blocks = ["## Numerical stability"]
    blocks.append(para(f"""`decant check stability` runs {len(cases)} cases kept in the repository
        (sessions in `recordings/stability/`, the vessels they add in `vessels/stability/`, the
        cases in `src/stability/`). Each states what it expects and checks it; the tests run the
        whole suite with `--quick` (fewer frames, coarser tables). This run: {passed} of
        {len(cases)} cases passed, {held} of {checks} checks held, the cases together
        {f(sum(c['ms'] for c in cases) / 1000, 1)} s"""
        + (f" ({f(wall, 1)} s for the whole command)." if wall else ".")))

    def dv(c, m):
        return e(c["worst_dv"].get(m), 2) if m in c["worst_dv"] else "—"

    rows = [[c["name"], c["stresses"], f"{sum(1 for k in c['checks'] if k['pass'])}/{len(c['checks'])}",
             "pass" if c["pass"] else "**FAIL**", e(c["worst_conservation_error"], 1), c["solver_iterations"],
             dv(c, "paper-lut"), dv(c, "hull-lut"), c["non_finite"], f(c["ms"], 0)] for c in cases]
    blocks.append(table(
        ["case", "stresses", "invariants held", "pass", "worst conservation cc", "solver iterations",
         "worst ΔV paper-lut cc", "worst ΔV hull-lut cc", "NaN/Inf", "ms"],
        ["l", "l", "r", "l", "r", "r", "r", "r", "r", "r"], rows))

    note = """(ΔV columns: the worst difference of any vessel's volume in any frame from the exact
        run, with each table kind; "—" where a case compares none. 0 for hull-lut where its cells
        near level mouths are answered exactly."""
    paper = [(c["worst_dv"]["paper-lut"], c["name"]) for c in cases if "paper-lut" in c["worst_dv"]]
    if paper:
        worst, name = max(paper)
        note += f" The paper's table errs most in `{name}`, by {f(worst, 0)} cc"
        note += ": its Vm errs most where A is large, as in the nearly level tray.)" if name == "plate_and_needle" else ".)"
    else:
        note += ")"
    blocks.append(para(note))
    blocks.append(para("""Solver iterations: the most uphold iterations in any frame (Newton unless
        a case's figures say otherwise). What each case expects and every check it made, with
        the numbers behind it, are listed case by case at the end of this section."""))

    # What the suite found: the fixes, with today's figures where a case measures them.
    found = ["What the suite found and what was fixed:", ""]
    found.append(para("""- **Spilled particles were caught back by their own vessel.** Falling from F
        down a vertical outer wall, a particle grazes the cavity's boundary; an upright box filled
        past Vm re-caught nearly all of its spilled particles. Now a spilled particle cannot rejoin
        its vessel until it has left its enclosing sphere."""))
    t = by.get("timestep", {}).get("figures", {})
    fps = ["1", "24", "1000"]
    mouth = [t.get(f"through_the_mouth_at_{n}_fps") for n in fps]
    wall_in = [t.get(f"swept_in_by_the_wall_at_{n}_fps") for n in fps]
    tunnel = """- **Tunnelling at long steps.** The catch test took the chord of the step's parabola,
        and particles emitted during a step were not tested until the next one: at dt = 1 s a cup
        sliding under a stream caught far fewer particles than at dt = 1/1000 s. The crossing is
        now solved on the parabola and emitted particles are tested on their part of the step"""
    if not any(missing(x) for x in mouth + wall_in):
        counts = f"{f(mouth[0])} through the mouth at dt = 1 s, 1/24 s and 1/1000 s alike" if len(set(mouth)) == 1 \
            else f"{f(mouth[0])}, {f(mouth[1])} and {f(mouth[2])} through the mouth at dt = 1 s, 1/24 s and 1/1000 s"
        tunnel += f""" (`timestep`: {counts}; a moving wall also sweeps in {f(wall_in[0])},
            {f(wall_in[1])} and {f(wall_in[2])} particles: the model has no splash,
            `src/interaction/README.md`)."""
    else:
        tunnel += " (the `timestep` case)."
    found.append(para(tunnel))
    s = by.get("stiff_uphold")
    newton = """- **Newton far from its warm start** took many iterations in the stiff uphold when the
        plunger was lifted out; it now restarts once from the undisturbed level"""
    if s and "fixed_point_iterations" in s["figures"]:
        fp = s["figures"]
        newton += f""" ({s['solver_iterations']} iterations at most in `stiff_uphold`, against
            {grouped(fp['fixed_point_iterations'])} for the paper's fixed-point iteration, whose
            true error there is {e(fp.get('fixed_point_true_error_cm'), 1)} cm at its stopping
            rule)."""
    else:
        newton += "."
    found.append(para(newton))
    found.append(para("""- **Faucet counts lost a particle to rounding** (one short of rate × time ×
        particles per cc), which also made particle counts depend on the units (the `scale`
        case)."""))
    found.append("- **A faucet with rate 0** still turned the particle stream on.")
    found.append(para("""- A vessel pushed through the tank's bottom, or larger than its container,
        is now reported as a `cuts_through` event."""))
    blocks.append("\n".join(found))
    blocks.append(para("""Bad input: every loader and command-line value answers with exit code 2
        and a message naming the file, field, line or option and what would be valid. Absurd
        sizes are refused up front with what they would need: more than 10⁶ frames (with the
        recording size), faucets that would keep more than 5·10⁷ particles in flight (flight time
        from the faucet to the drain height), an initial volume that would spill more than that
        at once, `bench --particles` beyond it."""))

    blocks.append("### Each case: what it expects, its checks and figures")
    lines = []
    for c in cases:
        lines.append(f"**{c['name']}** — expected: {c['expected']}\n")
        for k in c["checks"]:
            lines.append(f"- {'✓' if k['pass'] else '✗ **failed**'} {k['what']}: {k['detail']}")
        if c["figures"]:
            lines.append("- figures: " + ", ".join(f"`{k}` = {e(v, 4)}" for k, v in c["figures"].items()))
        lines.append("")
    blocks.append("\n".join(lines).rstrip())
    return blocks


# --- speed -----------------------------------------------------------------------------------


def speed(b, meta):
    quick = meta.get("quick") or b["effort"]["calls"] < 2000
    reps = BENCH_REPS_QUICK if quick else BENCH_REPS
    geo = {g["vessel"]: g for g in b["geometry"]}
    tables = b["tables"]
    exact_view = {r["vessel"]: r["v_ns_view"] for r in tables if r["method"] == "exact"}
    wall = meta["seconds"].get("bench")
    blocks = ["## Speed"]
    blocks.append(para(f"""`decant bench` measures, with medians and every ratio against a baseline
        measured in the same run (`--json` for machines, `--quick` for a smoke test)"""
        + (f"; this run took {f(wall / 60, 1)} min:" if wall else ":")))

    eff = b["effort"]
    blocks.append(f"Exact vessel functions (median of {eff['batches']} batches × {eff['calls']} calls; "
                  "baseline: one unclipped pass over the same triangles)")
    blocks.append(table(
        ["vessel", "triangles", "faces", "v ns (new tilt)", "v ns (same tilt)", "baseline ns", "v / baseline",
         "h ns (warm)", "v evals per h (warm)", "v evals per h (cold)"],
        ["l"] + ["r"] * 9,
        [[g["vessel"], g["triangles"], g["faces"], f(g["v_ns"]), f(g["v_same_tilt_ns"]), f(g["baseline_ns"]),
          f(g["v_vs_baseline"], 2), f(g["h_warm_ns"]), f(g["h_warm_evaluations"], 2), f(g["h_cold_evaluations"], 2)]
         for g in b["geometry"]]))

    blocks.append("Tables next to exact (median ns per query; new tilt: the tilt's set-up included; view: set up "
                  "once per tilt, as a simulation frame asks; ΔV: worst over "
                  f"{eff['calls']} fixed-seed samples)")
    blocks.append(table(
        ["vessel", "method", "memory", "build ms", "v ns (new tilt)", "h ns (new tilt)", "v ns (view)",
         "h ns (view)", "v view / exact view", "worst ΔV cc"],
        ["l", "l"] + ["r"] * 8,
        [[r["vessel"], r["method"], human_bytes(r["bytes"]), f(r["build_ms"]), f(r["v_ns"]), f(r["h_ns"]),
          f(r["v_ns_view"]), f(r["h_ns_view"]), f(r["v_ns_view"] / exact_view[r["vessel"]], 2), e(r["worst_dv"], 3)]
         for r in tables]))

    sc = b["paper_scene"]
    blocks.append(f"Paper scene without logging (median of {runs(reps)})")
    blocks.append(table(["session", "frames", "peak particles", "frames/s", "ms/frame"], ["l", "r", "r", "r", "r"],
                        [[sc["session"], sc["frames"], sc["peak_particles"], f(sc["fps"]), f(sc["ms_per_frame"], 4)]]))

    lg = b["logging"]
    if lg.get("process"):
        pr = lg["process"]
        blocks.append(f"Logging to a .rrd file, the scene stepped {pr['frames']} frames by `decant run` in its own "
                      f"process, bare (--no-log) and saving the file, alternating (medians of {runs(reps)}; aim: at "
                      f"most 1.5×)")
        blocks.append(table(["s bare", "s logged", "logged / bare"], ["r"] * 3,
                            [[f(pr["bare_s"], 3), f(pr["logged_s"], 3), f(pr["ratio"], 2)]]))
    blocks.append(f"The same inside one process: the stepping and the recording alone (medians of {runs(reps)} each, "
                  "measured in the same call)")
    blocks.append(table(
        ["frames/s bare", "frames/s logged", "logging cost (bare / logged)", "bytes per frame", "open ms",
         "in per-frame calls ms", "finish ms"], ["r"] * 7,
        [[f(lg["fps_bare"]), f(lg["fps_logged"]), f(lg["logging_cost"], 2), f(lg["bytes_per_frame"]),
          f(lg["open_ms"], 1), f(lg["frames_ms"], 1), f(lg["finish_ms"], 1)]]))

    blocks.append("The liquid drawn as a solid (world/vessels/{id}/liquid), the same logged run with it and "
                  "without (aim: at most 1.2×)")
    blocks.append(table(["frames/s logged without", "cost (with / without)", "µs per frame", "bytes per frame"],
                        ["r"] * 4,
                        [[f(lg["fps_logged_without_body"]), f(lg["liquid_body_cost"], 2),
                          f(lg["liquid_body_us_per_frame"], 1), f(lg["liquid_body_bytes_per_frame"])]]))
    hemi = geo.get("hemisphere_r5")
    without = lg["bytes_per_frame"] - lg["liquid_body_bytes_per_frame"]
    solid = f"""In this run the liquid solid cost {f(lg['liquid_body_cost'], 2)}× the logged run
        without it (aim: at most 1.2×, {aim(lg['liquid_body_cost'] <= 1.2)}), {f(lg['liquid_body_us_per_frame'], 0)} µs and
        {f(lg['liquid_body_bytes_per_frame'] / 1000, 1)} kB a frame on the paper's scene; the
        figure moves from call to call on a 2-core machine, so judge it over several calls. The
        recorder decides when a vessel's solids are due and what they are cut from
        (`surface::Cut`, no clipping), and a drawing thread cuts them and logs the meshes at that
        frame's times, in order (`src/logging/liquid.rs`): the meshes are the same, the work moves
        to the second core, and finishing waits for the queue. The convex vessels' free surfaces
        are cut there too, from a `surface::Sheet`. What is left is the second core's
        share: cutting the solids of the paper's"""
    solid += f" {grouped(hemi['triangles'])}-triangle hemisphere" if hemi else " hemisphere"
    solid += """ and serialising them (their two large columns built as Arrow arrays from flat
        buffers rather than element by element through the archetype's builder), and the SDK's
        file sink, which compresses every chunk (LZ4, not configurable in 0.36.3)"""
    if without > 0:
        solid += f": with the solids the file is {f(lg['bytes_per_frame'] / without, 1)}× larger"
    solid += """. Cutting and logging the solids on the stepping thread, and drawing the walls
        under the level once per run as per-run entities shown and cleared, were both tried and
        cost more. `--no-liquid-body` leaves it out."""
    blocks.append(para(solid))

    plan = b["plan"]
    blocks.append(f"What the plan saves: each session logged to a file with its plan and with it off (--no-plan), "
                  f"medians of {runs(reps)}")
    blocks.append(table(
        ["session", "plan ms", "ms with plan", "ms, everything on", "time saved", ".rrd with plan",
         ".rrd, everything on", "size saved"], ["l"] + ["r"] * 7,
        [[p["session"], f(p["plan_ms"], 2), f(p["ms_planned"], 1), f(p["ms_everything"], 1),
          f"{100 * (1 - p['ms_planned'] / p['ms_everything']):.0f}%", p["bytes_planned"], p["bytes_everything"],
          f"{100 * (1 - p['bytes_planned'] / max(p['bytes_everything'], 1)):.1f}%"] for p in plan]))

    pa = b["particles"]
    blocks.append(f"Particle stepping at {pa['particles']} particles (ns per particle per step, medians; "
                  "baseline: copying the same arrays)")
    blocks.append(table(["memcpy", "move", "move / memcpy", "world step", "world step / memcpy"], ["r"] * 5,
                        [[f(pa["memcpy_ns"], 2), f(pa["move_ns"], 2), f(pa["move_vs_memcpy"], 2),
                          f(pa["world_step_ns"], 2), f(pa["world_step_vs_memcpy"], 2)]]))

    pl = b["particle_logging"]
    blocks.append(f"Logging {pl['particles']} particles to a file, {pl['frames']} frames (medians; the budget draws "
                  "every k-th particle, the true count is still logged)")
    blocks.append(table(["drawn per frame", "ms per frame", "bytes per frame"], ["l", "r", "r"],
                        [[f"budget {pl['budget']}", f(pl["ms_per_frame_budget"], 1), f(pl["bytes_per_frame_budget"])],
                         [f"all {pl['particles']}", f(pl["ms_per_frame_all"], 1), f(pl["bytes_per_frame_all"])]]))

    blocks.append(para("""The logged/bare ratio varies from run to run on a 2-core machine (the
        Rerun file sink's thread competes for the second core); so do the ms columns of the plan
        table, by more than the plan saves in time, and the particle stepping rows (memcpy itself
        moves from one call to the next on a VM)."""))

    ml = b["mesh_load"]
    bullets = []
    bullets.append(para(f"""- **Particles** are structure-of-arrays and stepped in fixed chunks of
        32 768 in parallel (rayon), the chunks' results merged in chunk order, so a run is
        bit-identical on any number of threads (a test runs 1, 2 and 3); caught and drained
        particles are removed by moving the last ones into their places (O(removed)). At
        {grouped(pa['particles'])} particles a step cost {f(pa['world_step_vs_memcpy'], 2)}× a plain
        copy of the same arrays measured in the same call (aim: within 2×,
        {aim(pa['world_step_vs_memcpy'] <= 2)}; the ratio moves a good deal between calls). The
        fused move-and-cull loop is bound by its branches and memory, not by arithmetic: splitting it into a vectorised move and a cull pass was
        measured slower and left out; the catch tests are culled by each vessel's bounding box
        swept over the step (its corners at both ends, grown by the turn and the longest path)
        and its enclosing sphere: six comparisons and one squared distance per particle and
        vessel."""))
    bullets.append(para(f"""- **The paper scene** ran at {grouped(b['paper_fps_bare'])} frames/s
        bare (aim ≥ 20 000, {aim(b['paper_fps_bare'] >= 20000)}) and
        {grouped(b['paper_fps_logged'])} logged to a file (aim ≥ 2 000,
        {aim(b['paper_fps_logged'] >= 2000)}), measured in the same call."""))
    bullets.append(para(f"""- **Logging {grouped(pl['particles'])} particles** keeps the recording
        usable: `world/particles` draws at most `--particle-budget` (default 100 000) per frame,
        every k-th by index, says so in `events` and logs the drawn count
        (`plots/particles/logged`) beside the true one (`plots/particles/airborne`): with the
        default budget {f(pl['bytes_per_frame_budget'] / 1e6, 1)} MB and
        {f(pl['ms_per_frame_budget'], 1)} ms a frame, against
        {f(pl['bytes_per_frame_all'] / 1e6, 1)} MB and {f(pl['ms_per_frame_all'], 1)} ms a frame
        with every particle drawn (table above)."""))
    bullets.append(para(f"""- **Loading a mesh vessel** (`mesh_load`): a walled cup of
        {grouped(ml['triangles'])} triangles as an OBJ in metres with z up, read, repaired, cut
        below its rim and made into its cavity and outer wall in {f(ml['load_ms'] / 1000, 2)} s
        (median; aim under 1 s, {aim(ml['load_ms'] < 1000)}), of which reading the file is {f(ml['read_ms'] / 1000, 2)} s."""))
    keys = ", ".join(f"`{k}`" for k in b)
    bullets.append(para(f"""- `decant bench --json` gives one object with {keys}:
        `table_ns_per_query` is the pure hull table through a view (worst vessel),
        `particle_table_ns_per_query` the hull table with stiff cells exact,
        `paper_table_ns_per_query` the paper's, `exact_ns_per_query` exact through a view, and
        `exact_vs_baseline` the worst v / baseline."""))
    blocks.append("\n".join(bullets))
    return blocks


def speed_more(b, meta):
    quick = meta.get("quick") or b["effort"]["calls"] < 2000
    reps = BENCH_REPS_QUICK if quick else BENCH_REPS
    blocks = ["### Compound vessels, scaling, the weir"]
    comp = b["compound"]
    blocks.append("Compound vessels next to the convex hull of their points (exact v at a new tilt, medians; settle: "
                  "where a volume poured in comes to rest; turn: what a frame of a turning vessel adds, re-settling "
                  "its bodies and Vm)")
    blocks.append(table(
        ["vessel", "parts", "triangles", "hull triangles", "fill v ns", "parts alone ns", "fill / parts", "hull v ns",
         "fill / hull", "settle µs", "turn µs", "turn in part v's"], ["l"] + ["r"] * 11,
        [[c["vessel"], c["parts"], c["triangles"], c["convex_triangles"], f(c["fill_ns"]), f(c["parts_ns"]),
          f(c["fill_vs_parts"], 2), f(c["convex_ns"]), f(c["fill_vs_convex"], 2), f(c["settle_us"], 1),
          f(c["turn_us"], 1), f(c["turn_in_parts"])] for c in comp]))
    step = comp[0]["tables"]["step_deg"] if comp else 1.0
    blocks.append(f"Compound vessels' per-part tables ({f(step, 1).removesuffix('.0')}° × "
                  f"{f(step, 1).removesuffix('.0')}° × r/100, ≤ 0.1 cc) at the same samples (stiff cells answered exactly)")
    blocks.append(table(
        ["vessel", "build ms", "KiB", "stated bound cc", "exact cells", "answered", "all parts v ns (exact)",
         "fill v ns", "level ns (exact)", "turn µs", "turn speed-up"], ["l"] + ["r"] * 10,
        [[c["vessel"], f(t["build_ms"]), f(t["bytes"] / 1024), e(t["stated_bound"], 2), pct(t["exact_cells"], 1),
          pct(t["answered"]), f"{f(t['parts_ns'])} ({f(c['parts_ns'])})", f(t["fill_ns"]),
          f"{f(t['level_ns'])} ({f(t['level_exact_ns'])})", f(t["turn_us"], 1), f(t["turn_speedup"], 2)]
         for c in comp for t in [c["tables"]]]))
    blocks.append(f"Whole frames of sessions with compound vessels, next to a convex pour (bare, medians of {runs(reps)})")
    blocks.append(table(
        ["session", "frames", "ms per frame (chosen)", "exact", "hull-lut (per part)", "most particles"],
        ["l"] + ["r"] * 5,
        [[r["session"], r["frames"], f(r["ms_per_frame"], 4), f(r["ms_per_frame_exact"], 4),
          f(r["ms_per_frame_hull_lut"], 4), r["peak_particles"]] for r in b["compound_frames"]]))

    blocks.append("Scaling: a grid of n cups, each tilting under its own faucet (bare, medians); without the broad "
                  "phase where it was measured (the smaller grids); every cup with its own copy of the shape at the "
                  "largest n")
    blocks.append(table(
        ["cups", "ms per frame", "without broad phase", "own shapes", "most airborne", "ms per cup",
         "per cup / at the smallest n"], ["r"] * 7,
        [[r["cups"], f(r["ms_per_frame"], 3), f(r["ms_per_frame_without_broad_phase"], 3),
          f(r["ms_per_frame_own_shapes"], 3), r["airborne"], f(r["ms_per_cup"], 4), f(r["vs_smallest"], 2)]
         for r in b["scaling"]]))
    blocks.append("Logging scaling: the grid above run by `decant run` in its own process, bare and logged to a file "
                  "(particles within 1 000 a frame), medians; aims: logged within 2× bare, at most 300 bytes per "
                  "vessel-frame at 300 cups, at most 300 MB at 1 000 cups")
    blocks.append(table(
        ["cups", "bare ms/frame", "logged ms/frame", "logged / bare", "bytes per vessel-frame", "peak MB (bare)"],
        ["r"] * 6,
        [[r["cups"], f(r["bare_ms_per_frame"], 3), f(r["logged_ms_per_frame"], 3), f(r["ratio"], 2),
          f(r["bytes_per_vessel_frame"]), f"{f(r['peak_mb'])} ({f(r['bare_peak_mb'])})"] for r in b["logging_scaling"]]))
    w = b["weir"]
    blocks.append(f"The weir outflow ({w['session']}, the frames where a vessel spills, run with its weir and with the "
                  "instant spill; fastest of the runs, median over the frames)")
    blocks.append(table(
        ["session", "frames", "weir step ms", "instant step ms", "weir / instant", "weir spill µs", "instant spill µs"],
        ["l"] + ["r"] * 6,
        [[w["session"], w["frames"], f(w["weir_step_ms"], 3), f(w["instant_step_ms"], 3), f(w["step_ratio"], 2),
          f(w["weir_spill_us"], 1), f(w["instant_spill_us"], 1)]]))
    ml = b["mesh_load"]
    blocks.append("Loading a mesh vessel: a walled cup as an OBJ in metres, z up, cut below its rim (medians; aim: "
                  "under 1 s)")
    blocks.append(table(["triangles", "read ms", "whole load ms", "cavity cc"], ["r"] * 4,
                        [[ml["triangles"], f(ml["read_ms"], 1), f(ml["load_ms"], 1), f(ml["volume"], 3)]]))
    return blocks


def plan_and_queries(b):
    plan = {p["session"]: p for p in b["plan"]}
    tables = b["tables"]
    geo = {g["vessel"]: g for g in b["geometry"]}
    blocks = ["### The plan"]

    def saved(p):
        return 100 * (1 - p["bytes_planned"] / max(p["bytes_everything"], 1))

    text = """Before stepping, `decant run` makes a plan from the whole session (`--plan` prints it
        and stops; the summary, `--json` and the recording's `events` include it): each vessel's
        functions (and the tilt range of its table), the pairs of vessels that can ever interfere
        (their enclosing spheres come within reach at some frame, allowing for each one's largest
        move in a step), the vessels that can be dipped (so need v⁺ and the `displaced` stream),
        whether particles can exist (a faucet flows, or some vessel could hold more than its least
        Vm over its orientations), the streams, and what it leaves out and why. Pairs outside the
        plan are never tested, v⁺ tables are built only for vessels with walls that can be dipped,
        and streams outside it are not logged. `--no-plan` turns it off to measure it (the plan
        table above): on the shipped sessions it saves little, because each of them uses nearly
        everything it could (their vessels meet, they all have particles)"""
    if plan:
        best = max(plan.values(), key=saved)
        text += f"; in this run it saved at most {f(saved(best), 1)}% of the file (`{best['session']}`"
        if best["session"] == "empty_and_full":
            text += ", whose full cup stands apart from the others"
        elif best["session"] == "catch_hold_spill":
            text += ": everything on logs `displaced` for its one vessel"
        text += f"). The plan itself cost {span([p['plan_ms'] for p in plan.values()], lambda x: f(x, 2))} ms."
    else:
        text += "."
    blocks.append(para(text))

    hemi = geo.get("hemisphere_r5")
    if hemi:
        blocks.append(para(f"""The hemisphere's {grouped(hemi['triangles'])} triangles (what its Vm
            needs to follow the true bowl's up to steep tilts: docs/guide.md, Vessel files) make the
            exact functions the paper scene's cost: triangles are kept in runs of 32 with per-tilt
            height ranges so a level skips or sums whole runs, and a vessel's functions are kept
            while it does not turn."""))

    def rows(pred):
        return [r for r in tables if pred(r["method"])]

    pure = rows(lambda m: m.startswith("hull-lut") and "≤" not in m)
    paper = rows(lambda m: m.startswith("paper-lut"))
    stiff = rows(lambda m: m.startswith("hull-lut") and "≤" in m)
    ns = lambda x: f(x, 0)
    text = f"""A table query is fastest the way a simulation frame asks it: the `View` of a vessel
        at the frame's tilt locates the tilt in the table once (cell, bilinear weights, F_y), and
        each v query is then one Hermite piece built from the four columns' blended (v, A):
        {span([r['v_ns_view'] for r in pure], ns)} ns for the hull table and
        {span([r['v_ns_view'] for r in paper], ns)} ns for the paper's in the table above (aim for
        the hull table: under 50 ns, {aim(max(r['v_ns_view'] for r in pure) < 50)}"""
    hp = next((r for r in pure if r["vessel"] == "hemisphere_r5"), None)
    exact_hemi = next((r for r in tables if r["vessel"] == "hemisphere_r5" and r["method"] == "exact"), None)
    if hp and exact_hemi and hp["exact_cells"] > 0:
        text += f"""; the hemisphere's row includes its level-mouth cells, {pct(hp['exact_cells'], 1)}
            of the samples, answered exactly at about {f(exact_hemi['v_ns_view'] / 1000, 1)} µs
            each, about {ns(hp['exact_cells'] * exact_hemi['v_ns_view'])} ns of the mean"""
    text += f"""). A query at a new tilt pays the trigonometry, the cell and the F search as well:
        {span([r['v_ns'] for r in pure], ns)} ns for the hull table,
        {span([r['v_ns'] for r in paper], ns)} ns for the paper's, which has no F search. h costs a
        binary search over the nodes and a Newton solve of one cubic:
        {span([r['h_ns_view'] for r in pure], ns)} ns through a view for the hull table. The
        `≤0.1cc` rows include the cells answered exactly"""
    if stiff:
        text += " (" + ", ".join(f"{r['vessel']} {pct(r['exact_cells'], 1)}" for r in stiff) + " of the cells)"
    text += """, which is why they are slower where many cells are stiff and exact evaluation is
        slow."""
    blocks.append(para(text))
    return blocks


# --- accuracy --------------------------------------------------------------------------------


def accuracy(acc, b, meta):
    rows = acc["rows"]
    by = {(r["vessel"], r["method"]): r for r in rows}
    geo = {g["vessel"]: g for g in b.get("geometry", [])}
    blocks = ["## Look-up tables: error against run time"]
    blocks.append("![Worst |ΔV| against ns per v query for the paper's two vessels](accuracy.svg)")
    plot_cmd = f"decant report accuracy {' '.join(ACCURACY_VESSELS)} --plot docs/accuracy.svg"
    blocks.append(f"(`{plot_cmd}`; " + (
        "drawn in the same run as the table below.)" if meta.get("plot") else
        "the picture is from an earlier run than the table below: `python3 docs/measurements.py --plot` redraws "
        "it with the tables.)"))
    blocks.append(para("""Each vessel's functions in a run come from exact evaluation or from a
        table, `--vessel-functions exact|paper-lut|hull-lut`. Without the option decant picks per
        vessel with a cost model of the whole run (modelled exact cost per frame against the
        table's build plus its queries; a table only when it costs less than half as much, and
        only the hull table, whose error stays below one particle, 1/N cc); the summary and
        `--json` say which was used and why. Tables are built in parallel and deterministically,
        only for the vessels that use one, and (hull table) only over the tilts the session's
        poses reach, widened by one step; a tilt outside that range is answered exactly and
        counted (`fallback_frames`). Table steps default to the finest of 0.5°, 1°, 2.5°, 5° that
        keeps the table within 20 000 tilt cells."""))
    exceeded = acc.get("exceeded", 0)
    blocks.append(f"`decant report accuracy {' '.join(ACCURACY_VESSELS)}` (the paper's two vessels)"
                  + (f"; **{exceeded} rows exceeded their stated bound**:" if exceeded else ":"))
    blocks.append(f"Error against exact over {acc['samples']} fixed-seed (tilt, level) and (tilt, volume) samples, "
                  "all tilts; ns are medians (new tilt: the tilt's set-up included; view: a simulation view set up "
                  "once at the tilt)")
    blocks.append(table(
        ["vessel", "method", "build ms", "memory", "v ns (new tilt)", "h ns (new tilt)", "v ns (view)", "h ns (view)",
         "worst ΔV cc", "mean ΔV cc", "worst ΔV / volume", "worst ΔH cm", "stated bound cc", "exact cells"],
        ["l", "l"] + ["r"] * 12,
        [[r["vessel"], r["method"], f(r["build_ms"]), human_bytes(r["bytes"]), f(r["v_ns"]), f(r["h_ns"]),
          f(r["v_ns_view"]), f(r["h_ns_view"]), e(r["worst_dv"], 3), e(r["mean_dv"], 3), e(r["worst_dv_relative"], 2),
          e(r["worst_dh"], 3), e(r["stated_bound"], 3), pct(r["exact_cells"], 1)] for r in rows]))

    def row(vessel, method):
        return by[(vessel, method)]

    cube, hemi = "cube_30", "hemisphere_r5"
    paper_cube = [r["worst_dv"] for r in rows if r["vessel"] == cube and r["method"].startswith("paper-lut")]
    bullets = []
    bullets.append(para(f"""- **paper-lut** is the paper's table: V over (θ, φ, H·100/r), trilinear,
        bands from the bottom to the overflow point, h by searching the same interpolant. Most of
        its error sits at the overflow point, where neighbouring columns clamp at their own Vm:
        {span(paper_cube, lambda x: f(x, 0))} cc on the 30 cm cube."""))
    pure5 = row(cube, "hull-lut 5°×5°×2r/100")
    bullets.append(para(f"""- **hull-lut** (the better table) stores the *closed* hull's volume
        below H (no clamp) with its exact slope A, Hermite in H, bilinear over (θ, φ), and clamps
        at the exact F_y from the sequential mouth search. At build time every cell's blend is
        checked against exact at its centre, halfway from it to each corner, at the middle of
        each edge and at its corners,
        each bounded over every level up to F_y (from the exact values at the H nodes and √A being
        concave in H, not sampled between them), and a face that can turn level inside the cell
        adds the most its kink can cost (area × extent × a quarter step); cells that could exceed
        the tolerance
        (`≤0.1cc`, one particle at N = 10), and cells where the mouth is level, answer by exact
        evaluation. Its stated bound (twice the largest checked error, plus the kinks and f32
        rounding) is part of its API, `report accuracy` exits 1 when a sample exceeds it, and
        `decant report bounds` holds it on generated vessels. Along H it is derived; across tilt
        it is still checked at those points: see `src/tables/README.md`. The pure table's stated bound grows
        where big faces turn level in a cell (the cube's {f(pure5['stated_bound'], 0)} cc at
        5°×5°×2r/100, against a worst sample of {f(pure5['worst_dv'], 0)} cc): the kink term is
        what such a face can cost, and only the ≤0.1cc table answers those cells exactly."""))
    subs = []
    subs.append(para("""- *On vessels no test ships*, `decant report bounds` (by default 200 generated convex
        vessels of eight families, 2000 samples each over every tilt and level) holds the stated
        bound. With the centre of each cell checked alone, generated vessels and two shipped ones
        (the jug, the frustum glass) erred above it at the default 5°×5°×2r/100 ≤0.1cc; checked at
        five tilts (the centre and halfway to each corner), fresh seeds still did, by up to 2.1×,
        along a cell's edges; checked at nine (the edges' middles too) and at the four corners, no
        sample of 146 seeds at 5°×5°×2r/100 ≤0.1cc (29 200 vessels) is above it, the worst 0.954×,
        nor of 20 seeds at 10°×10°×4r/100 ≤0.1cc, the worst 0.942×; the real mug and tray of
        `../shared/data/meshes/` hold it at 0.52× at most. Those figures are `decant report
        bounds`'s and the tests', not part of this file's three runs."""))

    coarse, fine = "hull-lut 10°×10°×4r/100", "paper-lut 2.5°×2.5°×1r/100"
    parts, met = [], True
    for v in (hemi, cube):
        h, p = row(v, coarse), row(v, fine)
        met &= h["worst_dv"] <= p["worst_dv"] and h["bytes"] * 10 <= p["bytes"]
        parts.append(f"by {e(h['worst_dv'], 2)} cc in {human_bytes(h['bytes'])} on the {NAMES[v]} against the paper "
                     f"table's {e(p['worst_dv'], 2)} cc in {human_bytes(p['bytes'])} at 2.5°")
    subs.append(para(f"""- *As accurate at a tenth of the memory* (the issue's measure, for the pure
        table): at 10°×10°×4r/100 it errs {' and '.join(parts)}: {'met' if met else '**not met in this run**'}
        (a test holds both)."""))

    best, paper25 = "hull-lut 5°×5°×2r/100 ≤0.1cc", row(hemi, fine)
    hb, cb, cp = row(hemi, best), row(cube, best), row(cube, fine)
    stiff_cube = [r["exact_cells"] for r in rows if r["vessel"] == cube and "≤" in r["method"]]
    exact_cube = row(cube, "exact")
    cube_tri = geo.get(cube, {}).get("triangles")
    text = f"""- *Below one particle* (0.1 cc at N = 10) within 16 MiB on both paper vessels, by
        answering the stiff cells exactly: {e(hb['worst_dv'], 2)} cc in {human_bytes(hb['bytes'])}
        on the hemisphere at 5° ({f(paper25['worst_dv'] / hb['worst_dv'], 0)}× the paper table's
        2.5° accuracy in {pct(hb['bytes'] / paper25['bytes'])} of its memory),
        {e(cb['worst_dv'], 2)} cc on the cube (about {grouped(cp['worst_dv'] / cb['worst_dv'])}×).
        On the cube {span_pct(stiff_cube)} of the cells are answered exactly: its
        900 cm² faces make v stiff in tilt near every axis, and there exact evaluation of"""
    text += f" {cube_tri} triangles" if cube_tri else " its triangles"
    text += f""" costs {f(exact_cube['v_ns_view'])} ns through a view, against
        {f(cb['v_ns_view'])} ns for this table."""
    subs.append(para(text))

    ratios, mem = [], []
    for steps in ("5°×5°×2r/100", "2.5°×2.5°×1r/100"):
        h, p = row(hemi, f"hull-lut {steps}"), row(hemi, f"paper-lut {steps}")
        ratios.append(p["worst_dv"] / h["worst_dv"])
        mem.append(h["bytes"] / p["bytes"])
    hundred = min(ratios) >= 100 and max(mem) <= 1
    subs.append(para(f"""- *100× at the same memory* is {'met' if hundred else 'not met'} by the pure
        table: on the hemisphere it is {span(ratios, lambda x: f(x, 0))}× more accurate than the
        paper table of the same steps, in {span(mem, lambda x: f(x, 1))}× its memory."""))
    bullets.append("\n".join("  " + s for s in subs))
    bullets.append(para("""- **depth-lut** indexes each column by the depth below its own overflow
        point (a first attempt, kept for comparison)."""))
    blocks.append("\n".join(bullets))
    blocks.append(para("""For the shipped sessions (a few hundred frames) exact evaluation is the
        cheaper choice over the whole run, and the default takes it, except in `uphold`, whose cup
        never turns (`decant report session recordings/uphold.json` compares the methods on it).
        Table design notes: `src/tables/README.md`."""))
    return blocks


def hand_measured():
    """The one table no one of the three runs carries: kept, marked, with its date."""
    return [
        "## Not generated: hand-measured notes",
        para("""These come from `decant report session`, which is not one of the three runs above:
            they were typed in from a run on 2026-12-14 and are not regenerated (run the command to
            see today's)."""),
        "`decant report session recordings/skim.json` (the tank is exact in every row but `hull-lut`), 2026-12-14:",
        table(["method", "build ms", "ms/frame", "worst ΔV cc (any vessel)", "worst ΔH cm",
               "worst Δ airborne particles"], ["l", "r", "r", "r", "r", "r"],
              [["exact", "0.5", "0.0444", "0", "0", "0"],
               ["paper-lut", "529", "0.0173", "0.10", "0.24", "1"],
               ["hull-lut", "80", "0.0206", "0", "3.6e-5", "0"]]),
        para("""`decant report session recordings/uphold.json`, 2026-12-14: the default picks a hull
            table for `uphold`'s cup (11 KiB, built in about 10 ms), 0.012 ms per frame against
            0.016 exact."""),
        "Where a logged run's time goes, `perf record` on this machine, 2026-12-25 (after the surfaces moved to the drawing thread):",
        "\n".join([
            "- **300 cups** (`logging_scaling`'s grid, `decant run --save --particle-budget 1000`): the SDK's file writer thread took as many samples as the stepping thread (1 140 against 1 178; the drawing thread 16% of all). Of the writer's, 38% went to the footer's manifest (built chunk by chunk and at the end), 30% to encoding each chunk for transport (Arrow IPC), 13% to LZ4. The file holds about 2 480 chunks, eight a cup (its hull, transform, surface, liquid and four plotted series), each one entity's whole run: so the writer, not the recorder (14% of the stepping thread), bounds the logged run, and a cup costs it per chunk, whatever the chunk holds. Run by run, alternating, the cups took the same wall time before and after the move (300: median 1.16 s against 1.21 s; 1 000: 3.70 s against 3.61 s, bare 1.38 s) and less memory (101 against 112 MB; 249 against 259 MB).",
            "- **The paper scene, 20 000 frames** (`decant bench --logging-only`, two calls of each build, alternating): time in the per-frame calls 10–11 ms against 19–21 ms before the move, finishing 10.4–10.7 against 13.7–15.6 ms (the statics sent to the writer right after open: about 1 ms of it). The ratio to the bare run moved within the noise of the bare run itself, which in the bench's own process differed by 40% between the two builds of the same stepping code (35 against 49 ms; run as processes, 200 000 frames `--no-log`, they took the same time): the ratio is not a fine enough measure of a change to the recorder alone. Of the finishing, the layout costs about 4.5 ms (measured without it): 2 ms on the stepping thread for the three memory streams the SDK's blueprint API needs, and its 25 chunks for the writer.",
            "- **The file writer's cost per chunk** (a scratch program sending N scalar series of 193 rows each through the SDK's `FileSink`, 2026-12-25): 0.08–0.10 ms and 1.6 kB of file a chunk with the footer (0.07–0.08 ms and 1.2 kB without), the same for N from 500 to 4 000; 0.08 ms for a chunk of one row, and about 0.11 µs more a row (2 000 rows: 0.3 ms). The 300 cups' 2 479 chunks are 3.5 MB of their 24.5 MB (58 bytes a vessel-frame) before any data.",
            "- **The 300 cups' end** (`perf` samples per thread in 0.1 s bins): after the stepping ended, the writer worked alone at a full core for 0.45 s (the bare run: 0.48 s), encoding the per-frame series, which go out as one chunk each when the run ends. Sent in two halves so the writer starts earlier, the run took longer (batches of 96 frames: 1.55–1.68 s against 1.18 s, 5 494 chunks against 2 479; drawn rows sent at 8 kB: 1.52–1.91 s, 5 357 chunks): a chunk costs the writer more than the overlap saves. So with eight entities a cup the logged run is at least about the bare run plus that tail, near the 2× aim before the recorder's own 12% of the stepping thread.",
            "- **The paper scene as processes** (`decant run recordings/catch_hold_spill.json --frames 20000`, `--no-log` against `--save`, alternating, 2026-12-25): 0.099–0.107 s against 0.142–0.146 s, 1.44×; `decant bench` now measures it so beside the in-process row (1.35× in its first run).",
            "- **Where the 300 cups' bytes go on disk** (each chunk of the file decoded and compressed again with LZ4 on its own, 19.0 MB of the 24.5 MB file; the rest is the footer and each message's framing, 2026-12-25): the liquid solids 6.3 MB (vertex positions 3.4, triangles 2.5), the four plotted series 6.1 MB (values 2.2, `sim_time` 1.4, row ids 1.1, `frame` 0.7: 26 bytes a row each, one value and two timelines), the surfaces 2.7 MB, the hulls 1.5 MB, the transforms 1.4 MB, the particles 1.0 MB. The f32 positions and f64 values do not compress; the timelines and ids are the SDK's per row. So at 300 bytes a vessel-frame the file would have to lose 30% of what it holds, not of its overhead.",
            "- **Drawn rows sending only what changed** (tried 2026-12-25, not kept): a liquid solid whose triangles are its last row's, and a surface's colours and radii, left out of the row (the viewer's latest-at reads them as before). In memory the 300 cups' rows went from 50.9 to 47.5 MiB, but the file grew from 24.5 to 27.4 MB: LZ4 already takes a row equal to the one before it in the same chunk for almost nothing (one cup's liquid triangles compress to 8 238 bytes with the repeats and 8 245 without), and the SDK wrote the chunks with null cells larger.",
        ]),
    ]


def render(data, meta):
    doc = Doc()
    doc.add(*header(meta, None))
    doc.section("Numerical stability", stability, data["stability"], meta)
    doc.section("Speed", speed, data["bench"], meta)
    doc.section("The plan and table queries", plan_and_queries, data["bench"])
    doc.section("Compound vessels, scaling, the weir", speed_more, data["bench"], meta)
    doc.section("Look-up tables", accuracy, data["accuracy"], data["bench"], meta)
    doc.add(*hand_measured())
    return doc


def check_tables(text):
    """Every markdown table has the same number of columns in every row."""
    problems = []
    lines = text.split("\n")
    i = 0
    while i < len(lines):
        if lines[i].startswith("|"):
            start, widths = i, []
            while i < len(lines) and lines[i].startswith("|"):
                row = lines[i].replace("\\|", "")
                widths.append(row.count("|") - 1)
                i += 1
            if len(set(widths)) != 1:
                problems.append(f"table at line {start + 1}: column counts {sorted(set(widths))}")
        else:
            i += 1
    return problems


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--decant", default="target/release/decant", help="the decant binary (default: %(default)s)")
    ap.add_argument("--from", dest="source", metavar="DIR",
                    help="render saved bench.json, accuracy.json and stability.json (and meta.json) from DIR")
    ap.add_argument("--save", metavar="DIR", help="also save the JSON of the runs (and meta.json) in DIR")
    ap.add_argument("--out", metavar="FILE", help=f"write here instead of {DOC}")
    ap.add_argument("--quick", action="store_true", help="pass --quick to the three (a smoke test, not a measurement)")
    ap.add_argument("--plot", action="store_true", help=f"also redraw {PLOT} from the accuracy run")
    args = ap.parse_args()

    if args.source:
        if args.quick or args.plot:
            ap.error("--quick and --plot are for runs, not for --from")
        data, meta = load_saved(args.source)
    else:
        decant = os.path.abspath(args.decant)
        if not (os.path.isfile(decant) and os.access(decant, os.X_OK)):
            ap.error(f"no decant binary at {decant}: build one (cargo build --release) or give --decant PATH")
        data, meta = run_all(decant, args.quick, args.plot)
    if args.save:
        save(os.path.abspath(args.save), data, meta)

    doc = render(data, meta)
    text = doc.text()
    problems = check_tables(text)
    out = os.path.abspath(args.out) if args.out else os.path.join(ROOT, DOC)
    with open(out, "w") as fh:
        fh.write(text)
    print(f"measurements.py: wrote {out}", file=sys.stderr)
    for p in problems:
        print(f"measurements.py: {p}", file=sys.stderr)
    if doc.skipped or problems:
        sys.exit(1)


if __name__ == "__main__":
    main()
