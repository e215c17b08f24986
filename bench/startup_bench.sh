#!/usr/bin/env bash
# Start-up and the first EXR write of a process, new build against an old one,
# side by side in one run (issue 19.2):
#   1. `TOOL --help` of each tool (whole process; min and median of repeats,
#      wall and CPU time, and the shared libraries it loads);
#   2. `compare score REF CAND --map MAP` on 640x480 images: a whole process
#      that reads two EXRs and writes one (the old build loads OpenImageIO
#      for it), wall min and median;
#   3. bench_exr_write of the new build (per-compression table, first write).
# Usage: bench/startup_bench.sh [BUILD_DIR] [OLD_DIR] [FILE.exr]
#   BUILD_DIR defaults to ./build; OLD_DIR to none (new only). FILE.exr (e.g.
#   a 640x480 pathtracer output) is the image of parts 2 and 3; without it
#   part 2 is skipped and part 3 uses a synthetic image. BS_REPEATS (default 20).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$here/build}"
old="${2:-}"
file="${3:-}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
python3 - "$build" "$old" "${BS_REPEATS:-20}" "$file" "$work" <<'PY'
import os, resource, statistics, subprocess, sys, time
build, old, reps, file, work = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4], sys.argv[5]
def find(d, t):
    for p in (os.path.join(d, t, t), os.path.join(d, t), os.path.join(d, "bench", t)):
        if os.path.isfile(p) and os.access(p, os.X_OK):
            return p
    return None
def run(args):
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    a = time.perf_counter()
    subprocess.run(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    wall = time.perf_counter() - a
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
def libs(p):
    out = subprocess.run(["ldd", p], capture_output=True, text=True).stdout
    return sum(1 for l in out.splitlines() if "=>" in l or l.strip().startswith("/"))
def table(title, cmds):  # cmds: name -> (new args, old args or None)
    print(title)
    hdr = f"{'':22}{'new min':>10}{'med':>10}{'cpu':>9}"
    if old: hdr += f"{'old min':>10}{'med':>10}{'cpu':>9}{'new/old':>9}"
    print(hdr)
    for name, (n_args, o_args) in cmds.items():
        run(n_args); o_args and run(o_args)  # warm-up (page cache)
        n, o = [], []
        for _ in range(reps):  # alternate, so drift of the machine hits both
            n.append(run(n_args))
            if o_args: o.append(run(o_args))
        ms = lambda xs, i: 1e3 * min(x[i] for x in xs)
        med = lambda xs: 1e3 * statistics.median(x[0] for x in xs)
        line = f"{name:22}{ms(n,0):8.1f}ms{med(n):8.1f}ms{ms(n,1):7.1f}ms"
        if o_args:
            line += f"{ms(o,0):8.1f}ms{med(o):8.1f}ms{ms(o,1):7.1f}ms"
            line += f"{ms(n,0)/ms(o,0):9.3f}"
        print(line)
tools = ["pathtracer", "photon_count", "narrowbeam", "compare"]
helps = {}
for t in tools:
    p, q = find(build, t), (find(old, t) if old else None)
    if p: helps[t + " --help"] = ([p, "--help"], [q, "--help"] if q else None)
table(f"--help, whole process, {reps} runs each (min, median wall; min CPU)", helps)
print("shared libraries loaded (ldd): " + ", ".join(
    f"{t} {libs(find(build, t))}" + (f" (old {libs(find(old, t))})" if old and find(old, t) else "")
    for t in tools if find(build, t)))
cmp_new, cmp_old = find(build, "compare"), (find(old, "compare") if old else None)
if file and cmp_new:  # without a file: no whole-process read/write row
    maps = os.path.join(work, "map.exr")
    table("compare score FILE FILE --map MAP (reads 2 EXRs, writes 1), whole process",
          {"compare score --map": ([cmp_new, "score", file, file, "--map", maps],
                           [cmp_old, "score", file, file, "--map", maps] if cmp_old else None)})
PY
bench="$build/bench/bench_exr_write"
if [ -x "$bench" ]; then
  echo "bench_exr_write (new build): render4 (synthetic)${file:+ and $file}"
  "$bench" --repeats 5 ${file:+"$file"}
fi
