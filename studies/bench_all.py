"""Every benchmark in one command, and the table of docs/benchmarks.md regenerated from their outputs; not a test.

Run:  python studies/bench_all.py [--quick] [--only NAME ...] [--table-only]

Runs each benchmark script below in its own process (``--quick`` passes each script's quick flag where it has
one), one after the other so they do not compete for the two cores, with a line per script on stderr; a failing
script is reported and the others still run.  Then the section of ``docs/benchmarks.md`` between the markers
``<!-- bench_all:start -->`` and ``<!-- bench_all:end -->`` is rewritten: one row per benchmark with what it
measures against which baseline (each measured in the same run as its baseline) and its headline lines read from
the script's own ``studies/output/<name>.md``.  ``--table-only`` rewrites the table from the outputs already
there.  MoorPy is optional (``bench_mooring`` compares with it when installed).
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "studies" / "output"
DOC = ROOT / "docs" / "benchmarks.md"
START, END = "<!-- bench_all:start -->", "<!-- bench_all:end -->"

#: name -> (what it measures, its baseline in the same run, whether it takes --quick)
BENCHMARKS = {
    "bench_release": ("the same jobs in fresh processes (solves per load, the main job, a trace, import)",
                      "the code before issue 18 (c457795)", True),
    "bench_main": ("the quick-start command", "the same command, previous code", False),
    "bench_defaults": ("the default solve (verdict, stability) on the bench grid, N = 100",
                       "verify=False, stability=False", True),
    "bench_critical": ("critical-range points, N = 100 and 400", "the median smooth point of the same load", True),
    "bench_scaling": ("every load, seabed and obstacle at N = 1e3 ... 1e5 (CPU, memory, slopes)",
                      "log-log slope (target <= 1.1)", True),
    "bench_solve": ("single solves per formulation", "a textbook cvxpy chain", True),
    "bench_continuum": ("the continuum route", "MoorPy's catenary(), a discrete N = 100 solve", True),
    "bench_mooring": ("MoorPy's own cases", "MoorPy 1.3 catenary() (optional)", False),
    "bench_first_call": ("the continuum routes' first call of a process and steady call",
                         "MoorPy 1.3 catenary() in the same processes (optional)", True),
    "bench_membrane": ("membrane meridians, N = 200", "a string solve of the same N", False),
    "bench_trace": ("pseudo-arclength traces", "a sweep over the same range", True),
    "bench_dynamics": ("the paper's bead model", "solve at the same accuracy", False),
    "bench_disk": ("a catenary draped on a disk at N = 1e3 ... 1e5", "the same string suspended", True),
    "bench_discover": ("eqopt.discover on the tent (g - h, g - w)", "a single solve of the same scene", True),
    "bench_tent_diagram": ("the complete tent diagram (every branch, N = 50)", "the main job's sweep", False),
}


def _json_discover(d: dict) -> str:
    rows = d.get("discover_vs_solve", {})
    return "; ".join(f"N = {n}: {r['cpu_ratio_to_first_solve']:.0f}x a first solve of the scene, "
                     f"{r['cpu_ratio_to_solve']:.0f}x a repeated (cached) one (CPU; target {d.get('target', 50):g}x)"
                     for n, r in sorted(rows.items(), key=lambda kv: -int(kv[0])))


def _json_tent(d: dict) -> str:
    return (f"{d['ratio_cpu']:.1f}x the main sweep's CPU ({d['ratio_wall']:.1f}x wall; target {d['target']:g}x); "
            f"{d['diagram']['branches']} branches, {d['diagram']['points']} points")


def _json_disk(d: dict) -> str:
    runs = d["runs"]
    Ns = sorted({int(k.split("|")[2]) for k in runs if k.startswith("after|obstacle|")})
    ratio = ", ".join(f"{runs[f'after|obstacle|{n}']['cpu'] / runs[f'after|g|{n}']['cpu']:.2f}" for n in Ns)
    return f"disk / suspended CPU {ratio} at N = {', '.join(f'{n:g}' for n in Ns)} (target 1.5x)"


#: benchmarks whose headline is read from their JSON output (none, or no summary lines that say the ratio)
JSON_HEADLINES = {"bench_discover": _json_discover, "bench_tent_diagram": _json_tent, "bench_disk": _json_disk}


#: words that mark a line of a benchmark's summary as a result (a ratio, a slope, a target), not its set-up
RESULT = re.compile(r"(\d[\d.]*\s*x\b|\d×|ratio|slope|median|worst|target|faster|slower)", re.IGNORECASE)


def headline(name: str) -> str:
    """Up to three result lines of a benchmark's own summary (bullets or table rows that state a ratio, slope or
    target; else its first bullets), as one table cell."""
    path = OUT / f"{name}.md"
    if name in JSON_HEADLINES and (OUT / f"{name}.json").is_file():
        import json
        try:
            return JSON_HEADLINES[name](json.loads((OUT / f"{name}.json").read_text(encoding="utf-8")))
        except (KeyError, TypeError, ValueError) as exc:
            return f"(output not readable: {exc!r})"
    if not path.is_file():
        return "(no output yet: run the script)"
    lines = [ln.strip() for ln in path.read_text(encoding="utf-8").splitlines()]
    text = [ln.lstrip("*- ").strip() for ln in lines if ln and not ln.startswith(("#", "|"))]
    results = [ln for ln in text if RESULT.search(ln) and not re.search(r"machine|linux|generated by|written by",
                                                                         ln, re.IGNORECASE)]
    picked = (results or [ln for ln in lines if ln.startswith(("* ", "- "))])[:3]
    cell = "; ".join(picked) if picked else f"the table in `studies/output/{name}.md`"
    return re.sub(r"\s+", " ", cell).replace("|", "/")[:400]


def table() -> str:
    rows = ["| benchmark | measures | baseline (same run) | headline (from its output) |", "|---|---|---|---|"]
    for name, (what, base, _quick) in BENCHMARKS.items():
        rows.append(f"| [`{name}`](../studies/{name}.py) | {what} | {base} | {headline(name)} |")
    return "\n".join(rows)


def write_table() -> None:
    text = DOC.read_text(encoding="utf-8")
    block = f"{START}\n{table()}\n{END}"
    if START in text and END in text:
        text = text[:text.index(START)] + block + text[text.index(END) + len(END):]
    else:
        text = text.rstrip("\n") + "\n\n## All benchmarks (`python studies/bench_all.py`)\n\n" + block + "\n"
    DOC.write_text(text, encoding="utf-8")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="each script's quick mode where it has one")
    ap.add_argument("--only", nargs="+", choices=sorted(BENCHMARKS), help="run only these")
    ap.add_argument("--table-only", action="store_true", help="rewrite the docs table from the existing outputs")
    args = ap.parse_args(argv)
    failed = []
    if not args.table_only:
        names = args.only or list(BENCHMARKS)
        for k, name in enumerate(names, 1):
            cmd = [sys.executable, str(ROOT / "studies" / f"{name}.py")]
            if args.quick and BENCHMARKS[name][2]:
                cmd.append("--quick")
            t0 = time.perf_counter()
            print(f"[{k}/{len(names)}] {name} ...", file=sys.stderr, flush=True)
            proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
            took = time.perf_counter() - t0
            if proc.returncode != 0:
                failed.append(name)
                tail = (proc.stderr.strip().splitlines() or ["(no output)"])[-1]
                print(f"    failed after {took:.0f} s: {tail}", file=sys.stderr)
            else:
                print(f"    done in {took:.0f} s", file=sys.stderr)
    write_table()
    print(f"wrote the table in {DOC.relative_to(ROOT)}" + (f"; failed: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
