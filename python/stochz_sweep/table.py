"""The results table: one row per point, built from the run folders.

The run folders (DIR/runs/<hash>/result.json + stats.json) are the record; the
table is derived from them and rewritten whole (to a temporary name, then
renamed), so an interrupted sweep leaves a table of exactly the points whose
runs finished, each once.
"""
import json
import math
import os

FIXED_COLUMNS = ["scene", "status", "exit_code", "error", "wall_s", "config_hash"]


def lookup(stats, path):
    """A stats.json value by dotted path; a+b+c sums numeric paths; None if absent."""
    if "+" in path:
        total = 0
        for part in path.split("+"):
            v = lookup(stats, part)
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                return None
            total += v
        return total
    v = stats
    for k in path.split("."):
        if not isinstance(v, dict) or k not in v:
            return None
        v = v[k]
    if isinstance(v, (dict, list)):
        return json.dumps(v, sort_keys=True)
    return v


def _number(v):
    return not isinstance(v, bool) and isinstance(v, (int, float))


def ratio(a, b):
    if _number(a) and _number(b) and b != 0:
        return a / b
    return None


class Results:
    """Rows of a plan, from what the run folders hold."""

    def __init__(self, plan, runs_dir):
        self.plan, self.runs_dir = plan, runs_dir
        self.cache = {}  # hash -> (result dict, metric values) of finished runs

    def load(self, h):
        """The finished run h (ok or failed), or None when it has not run."""
        if h in self.cache:
            return self.cache[h]
        d = os.path.join(self.runs_dir, h)
        try:
            with open(os.path.join(d, "result.json"), encoding="utf-8") as f:
                res = json.load(f)
            metrics = {}
            if res.get("status") == "ok":
                with open(os.path.join(d, "stats.json"), encoding="utf-8") as f:
                    stats = json.load(f)
                metrics = {m: lookup(stats, m) for m in self.plan.spec.metrics}
        except (OSError, ValueError):
            return None
        self.cache[h] = (res, metrics)
        return self.cache[h]

    def forget(self, h):
        self.cache.pop(h, None)

    def is_done(self, h):
        r = self.load(h)
        return r is not None and r[0].get("status") == "ok"

    def columns(self):
        spec = self.plan.spec
        cols = FIXED_COLUMNS + spec.swept_keys() + list(spec.metrics)
        if spec.baseline:
            cols += [f"{m}/baseline" for m in spec.metrics] + ["baseline_hash"]
        return cols

    def rows(self):
        spec = self.plan.spec
        out = []
        for p in self.plan.points:
            r = self.load(p["hash"])
            if r is None:
                continue
            res, metrics = r
            row = {"scene": spec.scenes[p["scene"]], "status": res["status"], "exit_code": res["exit_code"],
                   "error": res.get("error", ""), "wall_s": res["wall_s"], "config_hash": p["hash"]}
            row.update(p["coords"])
            for m in spec.metrics:
                row[m] = metrics.get(m)
            if spec.baseline:
                b = self.load(p["baseline_hash"])
                bm = b[1] if b else {}
                for m in spec.metrics:
                    row[f"{m}/baseline"] = ratio(metrics.get(m), bm.get(m))
                row["baseline_hash"] = p["baseline_hash"]
            out.append(row)
        return out

    def frame(self):
        import pandas as pd
        cols = self.columns()
        rows = self.rows()
        data = {}
        for c in cols:
            vals = [r.get(c) for r in rows]
            data[c] = _column(vals)
        return pd.DataFrame(data, columns=cols)

    def write(self, out_dir):
        """results.csv and results.parquet, each written whole and renamed into place."""
        df = self.frame()
        tag = f".partial-{os.getpid()}"
        csv, pq = os.path.join(out_dir, "results.csv"), os.path.join(out_dir, "results.parquet")
        df.to_csv(csv + tag, index=False)
        df.to_parquet(pq + tag, index=False)
        os.replace(csv + tag, csv)
        os.replace(pq + tag, pq)
        return df


def _column(vals):
    """A typed pandas column: integers stay exact (Int64 with missing values), booleans
    boolean, numbers float64, anything mixed as text."""
    import pandas as pd
    present = [v for v in vals if v is not None and not (isinstance(v, float) and math.isnan(v))]
    if present and all(isinstance(v, bool) for v in present):
        return pd.array(vals, dtype="boolean")
    if present and all(_number(v) and isinstance(v, int) for v in present):
        return pd.array(vals, dtype="Int64")
    if present and all(_number(v) for v in present):
        return pd.array([float(v) if v is not None else None for v in vals], dtype="Float64")
    if all(isinstance(v, str) for v in present):
        return pd.array(vals, dtype="string")
    return pd.array([None if v is None else (v if isinstance(v, str) else json.dumps(v)) for v in vals],
                    dtype="string")
