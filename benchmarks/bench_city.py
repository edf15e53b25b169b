"""The city benchmark (issue 8 item 6): generated night cities lit end to end through the
headless script, each figure beside its baseline from the same run.

    python3 benchmarks/bench_city.py [--buildings 250 500 1000] [--compare 250] [--quick]
        [--baseline /work/main] [--blender /usr/bin/blender] [--work out/bench_city]
        [-- HEADLESS OPTIONS...]

For every case benchmarks/make_city.py writes the city (not timed), then
`blender -b CITY.blend --python addon/light_transfer/headless.py -- --example Example
--targets Targets --save LIT.blend` runs as a subprocess: wall time (the whole Blender process:
start, reading the file, the transfer, writing the lights, saving) and peak resident memory of
that process (os.wait4's ru_maxrss) and its CPU seconds (user + system: what the run costs
whatever else loads the machine), with the transfer's own seconds, light count and seconds per
stage (thread-seconds: stages run per part summed over parts) from its report.  With
--baseline TREE, every city is also lit by TREE's headless script and module (another checkout,
built), right before this checkout's, and each figure is given as a ratio against it.  Cases:
- scaling: half-linked cities (--linked-share 0.5, the rest distinct meshes) of each
  --buildings count; time and memory against the smallest as a ratio, with the ideal linear ratio;
- sharing at --compare buildings: all distinct meshes (the baseline), half linked duplicates,
  all linked duplicates, all identical unlinked copies (each its own mesh datablock, congruent
  up to a rotation and a uniform scale), each as a ratio against distinct;
- re-run: the headless script again on the lit file of every case, against its first run.
--quick: 20 buildings, for checking the script.  Options after "--" go to the headless script
(e.g. `-- --method mst`).  Needs Blender (Debian's /usr/bin/blender: `blender -b` loads a file).
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
MAKE_CITY = ROOT / "benchmarks" / "make_city.py"
HEADLESS = ROOT / "addon" / "light_transfer" / "headless.py"


def blender_env():
    """The environment for Blender: without this interpreter's own bin directory on PATH (a
    pyenv or venv Python there makes Debian's Blender take that Python's home, without the
    system's numpy)."""
    env = dict(os.environ)
    own = {os.path.dirname(sys.executable), os.path.join(sys.base_prefix, "bin")}
    if sys.base_prefix != "/usr":
        env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                      if p not in own)
    return env


def run(command, log, lines=None):
    """Runs command with stdout+stderr to `log`; returns (wall seconds, peak RSS in MiB, CPU
    seconds).  With `lines` (a list), appends (seconds since the start, line) for every line of
    output as it arrives, so the longest silence of a run can be measured."""
    with open(log, "w") as out:
        start = time.perf_counter()
        proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                env=blender_env(), text=True, errors="replace", bufsize=1)
        for line in proc.stdout:
            out.write(line)
            if lines is not None:
                lines.append((time.perf_counter() - start, line.rstrip("\n")))
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - start
        proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        tail = pathlib.Path(log).read_text(errors="replace").splitlines()[-15:]
        raise RuntimeError(f"{command[0]} failed ({proc.returncode}), see {log}:\n" +
                           "\n".join(tail))
    return wall, usage.ru_maxrss / 1024.0, usage.ru_utime + usage.ru_stime


def longest_silence(lines, wall):
    """The longest gap between the headless script's first progress line and the end of the
    process with no line printed (seconds), and the line that ended it (or "exit": Blender
    quitting after the script, which no line can cover)."""
    stamps = [(t, text) for t, text in lines if text.startswith("light_transfer:")]
    if not stamps:
        return wall, "exit"
    gaps = [(b[0] - a[0], b[1]) for a, b in zip(stamps, stamps[1:], strict=False)]
    gaps.append((wall - stamps[-1][0], "exit (after the last line)"))
    gap, after = max(gaps)
    return gap, after.replace("light_transfer:", "").strip()


def unlit_targets(report):
    """({reason: [count, first few (target, match distance)]} of the targets left without a light,
    {example part name: target parts lit from it}) from a headless report: the Blender side's
    skipped objects, the core's skipped target parts (a target is unlit when none of its parts
    got a light) and targets with no light for another reason."""
    core = report.get("core") or {}
    names = {p.get("index"): p.get("mesh_name", str(p.get("index")))
             for p in core.get("example_parts") or []}
    per_target = report.get("lights_per_target") or {}
    reasons, used = {}, {}

    def add(reason, target, distance):
        entry = reasons.setdefault(reason, [0, []])
        entry[0] += 1
        if len(entry[1]) < 5:
            entry[1].append((target, None if distance is None else round(distance, 3)))

    for target, reason in (report.get("skipped") or {}).items():
        add(f"not read: {reason}", target, None)
    parts = {}
    for part in core.get("target_parts") or []:
        parts.setdefault(part.get("target_name"), []).append(part)
        if not part.get("skipped"):
            key = names.get(part.get("example_part"), str(part.get("example_part")))
            used[key] = used.get(key, 0) + 1
    for target, count in per_target.items():
        if count:
            continue
        skipped = [p for p in parts.get(target, []) if p.get("skipped")]
        reason = skipped[0]["skipped"] if skipped else "no light placed"
        distance = min((p["match_distance"] for p in skipped
                        if p.get("match_distance") is not None), default=None)
        add(" ".join(str(reason).split()[:12]), target, distance)
    return reasons, used


def make_city(args, name, buildings, linked_share, copies):
    copies = args.copies if copies == "distinct" else copies
    out = args.work / f"{name}.blend"
    run([args.blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python",
         str(MAKE_CITY), "--", "--buildings", str(buildings), "--linked-share", str(linked_share),
         "--copies", copies, "--seed", str(args.seed), "--out", str(out)],
        args.work / f"{name}.make.log")
    return out, json.loads(out.with_suffix(".json").read_text())


def light(args, scene, saved, tag, tree=ROOT):
    report = saved.with_suffix(f".{tag}.json")
    headless = tree / "addon" / "light_transfer" / "headless.py"
    lines = []
    # --open-in-script: this checkout's script opens the file itself (headless.py --open), so
    # that the progress lines cover loading it; the baseline's is given the file as always.
    opening = ([args.blender, "-b", "--factory-startup"], ["--open", str(scene)])
    if not (args.open_in_script and tree == ROOT):
        opening = ([args.blender, "-b", str(scene)], [])
    wall, rss, cpu = run([*opening[0], "--python-exit-code", "1", "--python", str(headless),
                          "--", *opening[1], "--example", "Example", "--targets", "Targets",
                          *args.headless, "--save", str(saved), "--report", str(report)],
                         saved.with_suffix(f".{tag}.log"), lines)
    first_line = next((t for t, text in lines if text.startswith("light_transfer:")), wall)
    silence, before = longest_silence(lines, wall)
    data = json.loads(report.read_text())
    core = data.get("core") or {}
    unlit, examples = unlit_targets(data)
    return {"unlit": unlit, "example_parts_used": examples,
            "wall": wall, "rss": rss, "cpu": cpu, "transfer": data.get("seconds", 0.0),
            "lights": data.get("lights_created", 0), "skipped": len(data.get("skipped") or {}),
            "solved": core.get("solved_targets"), "stages": core.get("timings") or {},
            "load": os.getloadavg()[0], "first_line": first_line, "silence": silence,
            "silence_before": before}


def case(args, name, buildings, linked_share, copies):
    scene, summary = make_city(args, name, buildings, linked_share, copies)
    baseline = None
    if args.baseline:
        baseline = light(args, scene, args.work / f"{name}_base_lit.blend", "base", args.baseline)
    lit = args.work / f"{name}_lit.blend"
    first = light(args, scene, lit, "first")
    rerun = light(args, lit, args.work / f"{name}_relit.blend", "rerun") if args.rerun else None
    row = {"name": name, **summary, "first": first, "rerun": rerun, "baseline": baseline}
    print(f"bench_city: {json.dumps(row)}", flush=True)
    args.rows.append(row)
    return row


BASELINE_HEADER = ("| case | lights (base / ours) | wall (base / ours) | CPU s (base / ours) "
                   "| peak RSS (base / ours) | load | top stages, thread-s (base / ours) |\n"
                   "| --- | ---: | ---: | ---: | ---: | ---: | --- |")


def fmt_baseline(row):
    """One row against the baseline run on the same city file just before."""
    b, f = row["baseline"], row["first"]
    top = sorted(b["stages"], key=lambda k: -b["stages"][k])[:5]
    stages = ", ".join(f"{k} {b['stages'][k]:.1f} / {f['stages'].get(k, 0.0):.1f}" for k in top)
    return (f"| {row['name']} | {b['lights']:,} / {f['lights']:,} | {b['wall']:.1f} / "
            f"{f['wall']:.1f} s ({f['wall'] / b['wall']:.2f}x) | {b['cpu']:.1f} / {f['cpu']:.1f}"
            f" ({f['cpu'] / b['cpu']:.2f}x) | {b['rss'] / 1024:.2f} / {f['rss'] / 1024:.2f} GiB"
            f" | {b['load']:.0f} / {f['load']:.0f} | {stages} |")


def fmt(row, base=None, base_label=""):
    f, r = row["first"], row["rerun"]
    cells = [row["name"], f"{row['buildings']:,}", f"{row['triangles'] / 1e6:.2f} M",
             f"{f['lights']:,}", f"{f['wall']:.1f} s", f"{f['cpu']:.1f} s",
             f"{f['transfer']:.1f} s", f"{f['rss'] / 1024:.2f} GiB"]
    cells.append(f"{f['wall'] / base['first']['wall']:.2f}x {base_label}" if base else "")
    cells.append(f"{r['wall']:.1f} s ({r['wall'] / f['wall']:.2f}x)" if r else "-")
    silence = max(f["silence"], r["silence"] if r else 0.0)
    cells.append(f"{silence:.1f} s (first line at {f['first_line']:.1f} s)")
    return "| " + " | ".join(cells) + " |"


HEADER = ("| case | buildings | triangles | lights | wall (first) | CPU | transfer | peak RSS "
          "| ratio | re-run (vs first) | longest silence |\n"
          "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: | ---: |")


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    headless = argv[argv.index("--") + 1:] if "--" in argv else []
    argv = argv[:argv.index("--")] if "--" in argv else argv
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--buildings", type=int, nargs="+", default=[250, 500, 1000],
                        help="building counts of the scaling cases (half linked)")
    parser.add_argument("--compare", type=int, default=None,
                        help="building count of the sharing cases (default: the smallest)")
    parser.add_argument("--no-scaling", dest="scaling", action="store_false",
                        help="only the sharing cases")
    parser.add_argument("--no-compare", dest="sharing", action="store_false",
                        help="only the scaling cases")
    parser.add_argument("--no-rerun", dest="rerun", action="store_false",
                        help="skip the re-runs on the lit files")
    parser.add_argument("--quick", action="store_true", help="20 buildings, to check the script")
    parser.add_argument("--baseline", type=pathlib.Path, default=None,
                        help="another built checkout: light every city with it too, as a baseline")
    parser.add_argument("--copies", choices=("distinct", "mixed", "kenney", "varied"),
                        default="distinct",
                        help="the unlinked buildings of the scaling and distinct cases: "
                             "make_city.py's --copies (mixed: towers of many sizes and Kenney "
                             "houses; varied: several examples, towers, houses and lamp posts "
                             "turned, scaled and mirrored)")
    parser.add_argument("--open-in-script", action="store_true",
                        help="this checkout's headless script opens each file itself (--open), "
                             "so that loading is covered by progress lines")
    parser.add_argument("--blender", default="/usr/bin/blender")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--work", type=pathlib.Path, default=ROOT / "out" / "bench_city",
                        help="where the cities, lit files, logs and reports go")
    args = parser.parse_args(argv)
    args.headless = headless
    args.rows = []
    if args.quick:
        args.buildings, args.compare = [20], 20
    counts = sorted(args.buildings)
    if args.compare is None:
        args.compare = counts[0]
    args.work.mkdir(parents=True, exist_ok=True)
    print(f"bench_city: load average {os.getloadavg()[0]:.1f} {os.getloadavg()[1]:.1f} "
          f"{os.getloadavg()[2]:.1f} on {os.cpu_count()} cores; headless options {headless}",
          flush=True)

    rows = []
    if args.sharing:
        distinct = case(args, f"distinct_{args.compare}", args.compare, 0.0, "distinct")
        half = case(args, f"half_linked_{args.compare}", args.compare, 0.5, "distinct")
        linked = case(args, f"linked_{args.compare}", args.compare, 1.0, "distinct")
        identical = case(args, f"identical_{args.compare}", args.compare, 0.0, "identical")
        rows += [fmt(distinct, distinct, "(distinct)"), fmt(half, distinct, "vs distinct"),
                 fmt(linked, distinct, "vs distinct"), fmt(identical, distinct, "vs distinct")]
    if args.scaling:
        scaled = []
        for n in counts:
            if args.sharing and n == args.compare:
                scaled.append(half)
            else:
                scaled.append(case(args, f"half_linked_{n}", n, 0.5, "distinct"))
        for row in scaled:
            ideal = row["buildings"] / scaled[0]["buildings"]
            rows.append(fmt(row, scaled[0], f"vs {scaled[0]['buildings']} (linear {ideal:.1f}x)"))
    print(f"bench_city: load average at the end {os.getloadavg()[0]:.1f}")
    print(HEADER)
    for line in dict.fromkeys(rows):
        print(line)
    print("\nUnlit targets (reason: count, first few with their match distance) and the target "
          "parts lit from each example part:")
    for row in args.rows:
        f = row["first"]
        unlit = "; ".join(f"{reason}: {count} {few}" for reason, (count, few)
                          in f["unlit"].items()) or "none"
        print(f"- {row['name']}: unlit {unlit}; examples used {f['example_parts_used']}")
    if args.baseline:
        print(f"\nAgainst the baseline {args.baseline} (same city file, run just before):")
        print(BASELINE_HEADER)
        for row in args.rows:
            print(fmt_baseline(row))


if __name__ == "__main__":
    main()
