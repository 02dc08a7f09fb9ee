"""The tables of docs/results.md, "Figs 5-8", from a receptance-figures run (polars).

    python3 docs/scripts/receptance_bands.py results/receptance-figures [OTHER_RUN]

Prints the peaks of the first table (grid frequencies of the largest |H| in a band) and
the model differences: mean |20 log10(|H_a| / |H_b|)| over each band, dB, with the
largest in brackets. With a second run (e.g. the same study with another rail mesh), also
the change of each model's receptance between the runs, in the same form.
"""

import math
import sys

import polars as pl

BANDS = [(1, 100), (100, 400), (400, 1000), (1000, 3000)]
# (label, point, direction, load position)
CURVES = [
    ("rail vertical, mid-span (Fig 5a)", "rail", "vertical", "midspan"),
    ("rail vertical, over the sleeper (Fig 5b)", "rail", "vertical", "sleeper"),
    ("rail lateral, mid-span (Fig 6a)", "rail", "lateral", "midspan"),
    ("sleeper seat vertical, load over the sleeper (Fig 7)", "sleeper_seat", "vertical", "sleeper"),
    ("sleeper centroid vertical, load over the sleeper (Fig 7)", "sleeper_centroid", "vertical", "sleeper"),
    ("sleeper centroid lateral, load over the sleeper (Fig 8)", "sleeper_centroid", "lateral", "sleeper"),
    ("sleeper seat lateral, load over the sleeper (Fig 8)", "sleeper_seat", "lateral", "sleeper"),
]
# (label, point, direction, load position, band in Hz)
PEAKS = [
    ("first vertical peak (rail, mid-span)", "rail", "vertical", "midspan", (20, 100)),
    ("vertical pinned-pinned (rail, mid-span)", "rail", "vertical", "midspan", (900, 1300)),
    ("first lateral peak (rail, mid-span)", "rail", "lateral", "midspan", (20, 100)),
    ("lateral pinned-pinned (rail, mid-span)", "rail", "lateral", "midspan", (450, 700)),
    ("second vertical rail peak, mid-span", "rail", "vertical", "midspan", (200, 400)),
    ("second vertical rail peak, over the sleeper", "rail", "vertical", "sleeper", (200, 400)),
    ("sleeper seat vertical resonance, load over the sleeper", "sleeper_seat", "vertical", "sleeper", (450, 800)),
    ("sleeper seat vertical resonance, load at mid-span", "sleeper_seat", "vertical", "midspan", (450, 800)),
    ("sleeper lateral resonance, load over the sleeper", "sleeper_centroid", "lateral", "sleeper", (1200, 1700)),
]
KINDS = ["rigid", "beam", "solid"]


def curves(run):
    cases = pl.read_parquet(f"{run}/cases.parquet").select("case_id", "sleeper.kind")
    r = pl.read_parquet(f"{run}/receptance.parquet").join(cases, on="case_id")
    out = {}
    for (kind, point, direction, position), g in r.group_by(
        ["sleeper.kind", "point", "direction", "position"]
    ):
        g = g.sort("frequency_hz")
        out[(kind, point, direction, position)] = (
            g["frequency_hz"].to_list(),
            g["magnitude"].to_list(),
        )
    return out


def band_stats(f, a, b, lo, hi):
    d = [abs(20 * math.log10(x / y)) for fi, x, y in zip(f, a, b) if lo <= fi <= hi]
    return (sum(d) / len(d), max(d)) if d else (float("nan"), float("nan"))


def main():
    runs = sys.argv[1:]
    c = curves(runs[0])
    print("| quantity | rigid / beam / solid |\n|---|---|")
    for label, point, direction, position, (lo, hi) in PEAKS:
        cells = []
        for kind in KINDS:
            f, m = c[(kind, point, direction, position)]
            sel = [(mi, fi) for fi, mi in zip(f, m) if lo <= fi <= hi]
            cells.append(f"{max(sel)[1]:.0f}")
        print(f"| {label} | {' / '.join(cells)} Hz |")
    head = " | ".join(f"{lo}–{hi} Hz" for lo, hi in BANDS)
    print(f"\n| receptance | pair | {head} |\n|---|---|{'---|' * len(BANDS)}")
    for label, point, direction, position in CURVES:
        for i, (a, b) in enumerate([("beam", "rigid"), ("solid", "beam")]):
            f, ma = c[(a, point, direction, position)]
            _, mb = c[(b, point, direction, position)]
            cells = [
                "{:.2f} ({:.1f})".format(*band_stats(f, ma, mb, lo, hi)) for lo, hi in BANDS
            ]
            print(f"| {label if i == 0 else ''} | {a} − {b} | {' | '.join(cells)} |")
    if len(runs) > 1:
        o = curves(runs[1])
        print(f"\nChange from {runs[1]} to {runs[0]}, per model:\n")
        print(f"| receptance | model | {head} |\n|---|---|{'---|' * len(BANDS)}")
        for label, point, direction, position in CURVES:
            for i, kind in enumerate(KINDS):
                f, ma = c[(kind, point, direction, position)]
                f2, mb = o[(kind, point, direction, position)]
                assert f == f2, "the runs must share their frequencies"
                cells = [
                    "{:.2f} ({:.1f})".format(*band_stats(f, ma, mb, lo, hi))
                    for lo, hi in BANDS
                ]
                print(f"| {label if i == 0 else ''} | {kind} | {' | '.join(cells)} |")


if __name__ == "__main__":
    main()
