"""Whole-process time of `kanegen simulate --case 3 --powered` with no --out (to
/dev/null), --out f.csv and --out f.parquet: N rounds alternating the three,
wall and child CPU (getrusage). Usage: parquet_vs_csv.py KANEGEN DIR N."""
import os, resource, subprocess, sys, time, statistics
K = sys.argv[1]; d = sys.argv[2]; n = int(sys.argv[3])
cmds = {
  "none": [K, "simulate", "--case", "3", "--powered"],
  "csv": [K, "simulate", "--case", "3", "--powered", "--out", f"{d}/f.csv"],
  "parquet": [K, "simulate", "--case", "3", "--powered", "--out", f"{d}/f.parquet"],
}
res = {k: ([], []) for k in cmds}
for i in range(n):
    for k, c in cmds.items():
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN); t0 = time.perf_counter()
        out = subprocess.DEVNULL
        subprocess.run(c, stdout=out, stderr=subprocess.DEVNULL, check=True)
        t1 = time.perf_counter(); r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        res[k][0].append(t1 - t0); res[k][1].append((r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime))
for k, (w, c) in res.items():
    print(f"{k:8s} wall median {statistics.median(w)*1e3:7.1f} ms (min {min(w)*1e3:6.1f}); cpu median {statistics.median(c)*1e3:7.1f} ms (min {min(c)*1e3:6.1f})")
