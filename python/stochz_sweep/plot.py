"""`stochz sweep plot`: a metric against a key, one line per --by value, and
optionally the Pareto front of two metrics (both smaller-is-better).

Writes DIR/plots/<name>.png and .svg (matplotlib, no display needed). Lines and
markers carry SVG ids (gid): "series:<value>", "pareto:points", "pareto:front".
"""
import os

from .spec import SpecError


def pareto_front(points):
    """Indices of the points no other point dominates (both coordinates minimised):
    sorted by x then y, a point is on the front when its y is below every y before it."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], None
    for i in order:
        y = points[i][1]
        if best is None or y < best or points[i] == points[front[-1]]:  # an exact twin is not dominated
            front.append(i)
            best = y
    return front


def _read(out_dir):
    import pandas as pd
    pq, csv = os.path.join(out_dir, "results.parquet"), os.path.join(out_dir, "results.csv")
    if os.path.exists(pq):
        return pd.read_parquet(pq), pq
    if os.path.exists(csv):
        return pd.read_csv(csv), csv
    raise SpecError(out_dir, "", "no results.parquet or results.csv (run `stochz sweep SPEC --out DIR` first)")


def _safe(name):
    return "".join(c if c.isalnum() or c in "._-" else "_" for c in name)


def plot(out_dir, x, y, by=None, pareto=None, logx=False, logy=False):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    df, src = _read(out_dir)
    for opt, col in (("--x", x), ("--y", y), ("--by", by), ("--pareto", pareto)):
        if col is not None and col not in df.columns:
            raise SpecError(src, opt, f"no column \"{col}\" (columns: {', '.join(df.columns)})")
    ok = df[df["status"] == "ok"]
    if ok.empty:
        raise SpecError(src, "status", "no row with status ok to plot")
    for opt, col in (("--y", y), ("--pareto", pareto)):
        if col is not None and not pd.api.types.is_numeric_dtype(ok[col]):
            raise SpecError(src, opt, f"column \"{col}\" is not numeric")

    numeric_x = pd.api.types.is_numeric_dtype(ok[x])
    cats = [] if numeric_x else list(dict.fromkeys(ok[x].astype(str)))
    xpos = (lambda v: v) if numeric_x else (lambda v: cats.index(str(v)))
    groups = list(dict.fromkeys(ok[by])) if by else [None]

    ncols = 2 if pareto else 1
    fig, axes = plt.subplots(1, ncols, figsize=(6.4 * ncols, 4.6), squeeze=False)
    ax = axes[0][0]
    averaged = False
    for g in groups:
        sub = ok if g is None else ok[ok[by] == g]
        mean = sub.groupby(x, sort=True)[y].mean()
        averaged = averaged or (sub.groupby(x)[y].size() > 1).any()
        xs = [xpos(v) for v in mean.index]
        pts = sorted(zip(xs, mean.values))
        label = str(y) if g is None else f"{by}={g}"
        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=label,
                gid=f"series:{'all' if g is None else g}")
    if not numeric_x:
        ax.set_xticks(range(len(cats)))
        ax.set_xticklabels(cats, rotation=30, ha="right")
    if logx and numeric_x:
        from matplotlib.ticker import NullLocator, ScalarFormatter
        ax.set_xscale("log", base=2)
        ax.set_xticks(sorted(set(ok[x].astype(float))))  # the swept values, written as they are
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_locator(NullLocator())
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(x)
    ax.set_ylabel(y + (" (mean over the other keys)" if averaged else ""))
    ax.grid(True, alpha=0.3)
    if by:
        ax.legend(fontsize="small")

    if pareto:
        ax2 = axes[0][1]
        pts = list(zip(ok[pareto].astype(float), ok[y].astype(float)))
        ax2.scatter([p[0] for p in pts], [p[1] for p in pts], s=14, color="0.6", label="points", gid="pareto:points")
        front = pareto_front(pts)
        fx = [pts[i][0] for i in front]
        fy = [pts[i][1] for i in front]
        ax2.step(fx, fy, where="post", color="C3", marker="o", label="Pareto front", gid="pareto:front")
        labels = [c for c in ([x] + ([by] if by else [])) if c in ok.columns]
        rows = ok.iloc[front]
        for (px, py), (_, r) in zip(zip(fx, fy), rows.iterrows()):
            ax2.annotate(", ".join(str(r[c]) for c in labels), (px, py), fontsize=7,
                         xytext=(4, 4), textcoords="offset points")
        ax2.set_xlabel(pareto)
        ax2.set_ylabel(y)
        ax2.set_title("smaller is better on both axes", fontsize="small")
        ax2.grid(True, alpha=0.3)
        ax2.legend(fontsize="small")
    fig.tight_layout()

    name = _safe(f"{y}_vs_{x}" + (f"_by_{by}" if by else "") + (f"_pareto_{pareto}" if pareto else ""))
    plots = os.path.join(out_dir, "plots")
    os.makedirs(plots, exist_ok=True)
    paths = []
    for ext in ("png", "svg"):
        p = os.path.join(plots, f"{name}.{ext}")
        tmp = p + f".partial-{os.getpid()}"
        fig.savefig(tmp, format=ext, dpi=120)
        os.replace(tmp, p)
        paths.append(p)
    plt.close(fig)
    return paths
