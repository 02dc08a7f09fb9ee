"""Section statistics of a lateral sweep, as docs/results.md reports them.

    python3 docs/scripts/lateral_sections.py results/lateral-stiffness ballast.lateral_stiffness [SECTION_M]

Reads the study's cases.parquet, maxima.parquet, envelope.parquet and sections.parquet
(polars) and prints Markdown tables, each cell rigid / beam / solid:

- the maxima over the run (maxima.parquet: the probe chain);
- the largest value at any sleeper passed (envelope.parquet), over the run and over its
  first 500 m;
- the mean over the run's SECTION_M sections (default 100 m; the last, partial section
  left out) of each section's maximum, with the standard error of that mean (beam) from
  the section-to-section scatter: Q and the sleeper from envelope.parquet (sections from
  the first sleeper analysed), the car body from sections.parquet (sections at multiples
  of SECTION_M along the track; those shorter than half a section left out);
- the paired change along the sweep (beam): the mean over the sections of the ratio of
  two cases' section maxima, minus one, with its standard error; against the sweep's first
  value over all sections and over the first half of them, and step by step.

All cases of a sweep run over the same irregularity (one seed), so the ratio of two cases'
section maxima scatters far less than the section maxima themselves.
"""
import sys, math
import polars as pl
d, param = sys.argv[1], sys.argv[2]
sec = float(sys.argv[3]) if len(sys.argv) > 3 else 100.0
cases = pl.read_parquet(f"{d}/cases.parquet")
mx = pl.read_parquet(f"{d}/maxima.parquet")
env = pl.read_parquet(f"{d}/envelope.parquet")
secs = pl.read_parquet(f"{d}/sections.parquet")
kinds = ["rigid", "beam", "solid"]
vals = sorted(cases[param].unique().to_list())
def cell(xs, fmt):
    return " / ".join(fmt % x for x in xs)
rows = {}
for v in vals:
    for k in kinds:
        c = cases.filter((pl.col(param) == v) & (pl.col("sleeper.kind") == k))
        if c.height == 0: continue
        cid = c["case_id"][0]
        st = c["status"][0]
        if st != "ok":
            rows[(v, k)] = None; print("FAILED", v, k, c["error"][0]); continue
        m = mx.filter(pl.col("case_id") == cid).row(0, named=True)
        e = env.filter(pl.col("case_id") == cid).sort("x_m")
        x0 = e["x_m"].min()
        e = e.with_columns(((pl.col("x_m") - x0) // sec).alias("s"))
        ns = int(e["s"].max())  # last (partial) section dropped
        g = e.filter(pl.col("s") < ns).group_by("s").agg(
            pl.col("wheel_lateral_force_max").max().alias("q"),
            pl.col("sleeper_centroid_lateral_displacement").abs().max().alias("u"),
            pl.col("sleeper_centroid_lateral_acceleration_lp").abs().max().alias("a"),
        ).sort("s")
        cb = secs.filter((pl.col("case_id") == cid) & (pl.col("signal") == "car_body_lateral_acceleration_lp")).sort("section")
        # sections.parquet cuts the run at multiples of the section length along the track:
        # its first and last sections are partial; those shorter than half a section
        # (the last one, here) are left out, like the envelope's last partial section.
        cb = cb.filter(pl.col("length_m") >= 0.5 * sec)
        cbm = [max(abs(a), abs(b)) for a, b in zip(cb["max"], cb["min"])]
        half = e.filter(pl.col("x_m") - x0 <= 500.0)
        r = dict(
            q=m["wheel_lateral_force_max"] / 1e3, cb=m["car_body_lateral_acceleration_lp"],
            u=m["sleeper_centroid_lateral_displacement"] * 1e3, a=m["sleeper_centroid_lateral_acceleration"],
            alp=m["sleeper_centroid_lateral_acceleration_lp"],
            eq=e["wheel_lateral_force_max"].max() / 1e3, eu=e["sleeper_centroid_lateral_displacement"].abs().max() * 1e3,
            ea=e["sleeper_centroid_lateral_acceleration_lp"].abs().max(),
            hq=half["wheel_lateral_force_max"].max() / 1e3, hu=half["sleeper_centroid_lateral_displacement"].abs().max() * 1e3,
            sq=list(g["q"] / 1e3), su=list(g["u"] * 1e3), sa=list(g["a"]), scb=cbm,
            wall=c["wall_time_s"][0])
        rows[(v, k)] = r
def complete():
    """(value, [rigid, beam, solid] rows) of the sweep's values whose three cases are ok."""
    for v in vals:
        rs = [rows.get((v, k)) for k in kinds]
        if all(r is not None for r in rs):
            yield v, rs
        else:
            print(v, "incomplete")
def mean(xs): return sum(xs) / len(xs)
def se(xs):
    m = mean(xs); return math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1) / len(xs))
print(f"\n## maxima.parquet (probe chain, whole run after run-up); each cell rigid / beam / solid")
print(f"| {param} | Q max (kN) | car body lat lp (m/s²) | sleeper lat disp (mm) | sleeper lat acc (m/s²) | same lp |")
print("|---|---|---|---|---|---|")
for v, rs in complete():
    print(f"| {v:g} | {cell([r['q'] for r in rs], '%.2f')} | {cell([r['cb'] for r in rs], '%.4f')} | {cell([r['u'] for r in rs], '%.4f')} | {cell([r['a'] for r in rs], '%.2f')} | {cell([r['alp'] for r in rs], '%.2f')} |")
print(f"\n## envelope (every sleeper): max over the run; first 500 m in ()")
print(f"| {param} | Q (kN) | sleeper lat disp (mm) | sleeper lat acc lp (m/s²) |")
print("|---|---|---|---|")
for v, rs in complete():
    print(f"| {v:g} | {cell([r['eq'] for r in rs], '%.2f')} ({cell([r['hq'] for r in rs], '%.2f')}) | {cell([r['eu'] for r in rs], '%.3f')} ({cell([r['hu'] for r in rs], '%.3f')}) | {cell([r['ea'] for r in rs], '%.2f')} |")
print(f"\n## mean over {sec:g} m sections of the section maximum ± standard error (n sections); beam only, and rigid/solid mean")
print(f"| {param} | n | Q (kN) | car body lat lp (m/s²) | sleeper lat disp (mm) | sleeper lat acc lp (m/s²) |")
print("|---|---|---|---|---|---|")
for v, rs in complete():
    def f(key, fmt):
        return " / ".join((fmt % mean(r[key])) for r in rs) + (" ± " + fmt % se(rs[1][key]))
    print(f"| {v:g} | {len(rs[1]['sq'])} | {f('sq','%.1f')} | {f('scb','%.3f')} | {f('su','%.3f')} | {f('sa','%.2f')} |")
# paired trend: per-section difference to the first value, beam
print(f"\n## paired trend against the first value (beam): mean over sections of (section max / section max at {vals[0]:g}) - 1, ± s.e.; first half of the sections in ()")
base = rows.get((vals[0], "beam"))
if base:
    for v in vals[1:]:
        r = rows.get((v, "beam"))
        if not r: continue
        out = []
        for key in ["sq", "scb", "su", "sa"]:
            rat = [a / b - 1 for a, b in zip(r[key], base[key])]
            h = rat[: len(rat) // 2]
            out.append(f"{100*mean(rat):+.1f} ± {100*se(rat):.1f} % ({100*mean(h):+.1f})")
        print(f"| {v:g} | " + " | ".join(out) + " |")
print("\nwall per case (s):", {f"{k}": [round(rows[(v,k)]['wall'],1) for v in vals if rows.get((v,k))] for k in kinds})
print("\n## paired change from the previous value (beam), % ± s.e. over sections: Q | car body | disp | acc lp")
for i in range(1, len(vals)):
    a = rows.get((vals[i-1], "beam")); b = rows.get((vals[i], "beam"))
    if not a or not b: continue
    out = []
    for key in ["sq", "scb", "su", "sa"]:
        rat = [x / y - 1 for x, y in zip(b[key], a[key])]
        out.append(f"{100*mean(rat):+.1f} ± {100*se(rat):.1f}")
    print(f"| {vals[i-1]:g} → {vals[i]:g} | " + " | ".join(out) + " |")
