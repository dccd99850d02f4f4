"""The sweep spec (docs/SWEEPS.md): reading, structural checks and expansion into points.

Only the spec's own structure is checked here. Whether a key path exists and a
value is allowed is the C++ configuration's business: every point is resolved by
`stochz validate --points` (validate.py), so the schema lives in one place.
"""
import itertools
import json
import math
import os
import re

TOP_KEYS = ("scenes", "preset", "set", "cases", "grid", "zip", "seeds", "metrics", "baseline",
            "timeout_s", "description")

# Collected when the spec names no metrics: traffic, time, culling, the depth
# cache and the depth buffer's hash (which no architecture option may change).
DEFAULT_METRICS = [
    "frame.simulated_ns",
    "memory.bytes.total",
    "memory.bytes.depth_read",
    "memory.bytes.depth_write",
    "memory.bytes.hiz_read",
    "memory.bytes.hiz_write",
    "memory.transactions",
    "hiz.culled_16",
    "cache.depth.hits",
    "cache.depth.misses",
    "depth_buffer.hash",
]

KEY_RE = re.compile(r"^[A-Za-z0-9_]+(\.[A-Za-z0-9_]+)*$")


class SpecError(Exception):
    """Bad input: one line naming the spec file and the entry (exit 2)."""

    def __init__(self, file, entry, what):
        self.file, self.entry, self.what = file, entry, what
        super().__init__(f"{file}: {entry}: {what}" if entry else f"{file}: {what}")


def _scalar(v):
    return isinstance(v, (bool, int, str)) or (isinstance(v, float) and math.isfinite(v))


def _kind(v):
    return {dict: "an object", list: "a list", type(None): "null"}.get(type(v), type(v).__name__)


def set_arg(key, value):
    """The `--set` a value becomes: JSON for every value, so "16" stays a string."""
    return f"{key}={json.dumps(value)}"


def read_spec(path):
    """Parses a JSON or YAML (.yaml/.yml) spec file into a dict."""
    try:
        with open(path, "rb") as f:
            text = f.read().decode("utf-8")
    except OSError as e:
        raise SpecError(path, "", f"cannot open file ({e.strerror})")
    except UnicodeDecodeError:
        raise SpecError(path, "", "not UTF-8 text")
    if path.endswith((".yaml", ".yml")):
        import yaml
        try:
            doc = yaml.safe_load(text)
        except yaml.YAMLError as e:
            mark = getattr(e, "problem_mark", None)
            where = f"line {mark.line + 1}" if mark else ""
            raise SpecError(path, where, "malformed YAML (" + str(getattr(e, "problem", None) or e).replace("\n", " ") + ")")
    else:
        try:
            doc = json.loads(text, parse_constant=lambda c: float(c))
        except json.JSONDecodeError as e:
            raise SpecError(path, f"line {e.lineno}", f"malformed JSON ({e.msg})")
    if not isinstance(doc, dict):
        raise SpecError(path, "<root>", f"expected an object, got {_kind(doc)}")
    return doc


class Spec:
    """A checked spec: what varies, what is fixed, and the points it makes."""

    def __init__(self, path, doc, cwd=None):
        self.path = path
        self.doc = doc
        E = lambda entry, what: SpecError(path, entry, what)  # noqa: E731
        for k in doc:
            if k not in TOP_KEYS:
                raise E(k, "unknown spec key (expected " + ", ".join(TOP_KEYS) + ")")

        if not isinstance(doc.get("description", ""), str):
            raise E("description", "expected a string")

        # scenes: files (relative to the working directory, else to the spec's folder) or "default".
        scenes = doc.get("scenes", ["default"])
        if not isinstance(scenes, list) or not scenes:
            raise E("scenes", "expected a non-empty list of scene files or \"default\"")
        self.scenes, self.scene_files = [], []
        base = cwd or os.getcwd()
        spec_dir = os.path.dirname(os.path.abspath(path))
        for i, s in enumerate(scenes):
            if not isinstance(s, str) or not s:
                raise E(f"scenes[{i}]", f"expected a file name or \"default\", got {_kind(s)}")
            if s in self.scenes:
                raise E(f"scenes[{i}]", f"\"{s}\" is listed twice")
            self.scenes.append(s)
            if s == "default":
                self.scene_files.append(None)
                continue
            p = s if os.path.isabs(s) else os.path.join(base, s)
            if not os.path.exists(p) and not os.path.isabs(s) and os.path.exists(os.path.join(spec_dir, s)):
                p = os.path.join(spec_dir, s)
            if not os.path.isfile(p):
                raise E(f"scenes[{i}]", f"{s}: no such scene file")
            self.scene_files.append(os.path.abspath(p))

        self.preset = doc.get("preset")
        if self.preset is not None and (not isinstance(self.preset, str) or not self.preset):
            raise E("preset", f"expected a preset name, got {_kind(self.preset)}")

        def assignments(entry, obj):
            if not isinstance(obj, dict):
                raise E(entry, f"expected an object of key.path: value, got {_kind(obj)}")
            for k, v in obj.items():
                if not isinstance(k, str) or not KEY_RE.match(k):
                    raise E(f"{entry}.{k}", "expected a dotted key path (as for --set)")
                if not _scalar(v):
                    raise E(f"{entry}.{k}", f"expected a number, string or boolean, got {_kind(v)}")
            return dict(obj)

        def lists(entry, obj):
            if not isinstance(obj, dict):
                raise E(entry, f"expected an object of key.path: [values], got {_kind(obj)}")
            out = {}
            for k, vs in obj.items():
                if not isinstance(k, str) or not KEY_RE.match(k):
                    raise E(f"{entry}.{k}", "expected a dotted key path (as for --set)")
                if not isinstance(vs, list):
                    raise E(f"{entry}.{k}", f"expected a list of values, got {_kind(vs)}")
                if not vs:
                    raise E(f"{entry}.{k}", "empty list (a sweep over no values has no points)")
                seen = []
                for i, v in enumerate(vs):
                    if not _scalar(v):
                        raise E(f"{entry}.{k}[{i}]", f"expected a number, string or boolean, got {_kind(v)}")
                    if any(type(v) is type(w) and v == w for w in seen):
                        raise E(f"{entry}.{k}[{i}]", f"{json.dumps(v)} is listed twice")
                    seen.append(v)
                out[k] = list(vs)
            return out

        self.set = assignments("set", doc.get("set", {}))
        self.grid = lists("grid", doc.get("grid", {}))
        self.zip = lists("zip", doc.get("zip", {}))
        if self.zip:
            lens = {k: len(v) for k, v in self.zip.items()}
            first = next(iter(lens))
            for k, n in lens.items():
                if n != lens[first]:
                    raise E(f"zip.{k}", f"{n} values, but zip.{first} has {lens[first]} (zip lists move together)")
        self.zip_len = len(next(iter(self.zip.values()))) if self.zip else 0

        cases = doc.get("cases", {})
        if not isinstance(cases, dict):
            raise E("cases", f"expected an object of name: {{key.path: value}}, got {_kind(cases)}")
        if "cases" in doc and not cases:
            raise E("cases", "empty (a sweep over no cases has no points)")
        self.cases = {}
        for name, c in cases.items():
            if not isinstance(name, str) or not name:
                raise E("cases", "a case name must be a non-empty string")
            self.cases[name] = assignments(f"cases.{name}", c if c is not None else {})

        seeds = doc.get("seeds")
        self.seeds = None
        if seeds is not None:
            if not isinstance(seeds, list) or not seeds:
                raise E("seeds", "expected a non-empty list of integers")
            for i, s in enumerate(seeds):
                if isinstance(s, bool) or not isinstance(s, int) or s < 0:
                    raise E(f"seeds[{i}]", f"expected a non-negative integer, got {json.dumps(s)}")
                if s in seeds[:i]:
                    raise E(f"seeds[{i}]", f"{s} is listed twice")
            self.seeds = list(seeds)

        # A key is swept by one part only; `set` is the fixed part, which a case may override.
        owner = {}
        for part, keys in (("set", self.set), ("grid", self.grid), ("zip", self.zip),
                           ("seeds", {"scene.seed": 0} if self.seeds else {})):
            for k in keys:
                if k in owner:
                    raise E(f"{part}.{k}" if part != "seeds" else "seeds",
                            f"{k} is also given in {owner[k]} (a key is fixed or swept in one place)")
                owner[k] = part
        for name, c in self.cases.items():
            for k in c:
                if owner.get(k, "set") != "set":
                    raise E(f"cases.{name}.{k}", f"{k} is also swept in {owner[k]}")

        metrics = doc.get("metrics", DEFAULT_METRICS)
        if not isinstance(metrics, list) or not metrics:
            raise E("metrics", "expected a non-empty list of stats.json key paths")
        for i, m in enumerate(metrics):
            if not isinstance(m, str) or not all(KEY_RE.match(t) for t in m.split("+")):
                raise E(f"metrics[{i}]", "expected a stats.json key path, or paths joined by + (a sum)")
            if m in metrics[:i]:
                raise E(f"metrics[{i}]", f"{m} is listed twice")
        self.metrics = list(metrics)

        self.baseline = None
        if "baseline" in doc:
            b = doc["baseline"]
            if not isinstance(b, dict) or not b:
                raise E("baseline", "expected an object of key.path: value (and \"case\": name)")
            self.baseline = {}
            for k, v in b.items():
                if k == "case":
                    if not self.cases:
                        raise E("baseline.case", "the spec has no cases")
                    if v not in self.cases:
                        raise E("baseline.case", f"unknown case {json.dumps(v)} (expected one of "
                                + ", ".join(json.dumps(c) for c in self.cases) + ")")
                    self.baseline[k] = v
                    continue
                if not isinstance(k, str) or not KEY_RE.match(k):
                    raise E(f"baseline.{k}", "expected a dotted key path (as for --set)")
                if not _scalar(v):
                    raise E(f"baseline.{k}", f"expected a number, string or boolean, got {_kind(v)}")
                self.baseline[k] = v

        self.timeout_s = doc.get("timeout_s")
        if self.timeout_s is not None and (isinstance(self.timeout_s, bool) or not isinstance(self.timeout_s, (int, float))
                                           or not self.timeout_s > 0):
            raise E("timeout_s", "expected a positive number of seconds")

    def swept_keys(self):
        """The table's coordinate columns, in order: case, grid keys, zip keys, scene.seed."""
        keys = (["case"] if self.cases else []) + list(self.grid) + list(self.zip)
        return keys + (["scene.seed"] if self.seeds else [])

    def points(self):
        """Every point: scenes x seeds x cases x product(grid) x zip, in that nesting.

        A point is a dict: scene (index), coords ({column: value}) and sets, a
        list of (key, value, spec entry) applied in order after the preset.
        """
        out = []
        grid_items = list(self.grid.items())
        for si in range(len(self.scenes)):
            for seed_i, seed in enumerate(self.seeds or [None]):
                for case in (list(self.cases) or [None]):
                    for combo in itertools.product(*[range(len(vs)) for _, vs in grid_items]):
                        for zi in range(self.zip_len or 1):
                            coords, at = {}, {}
                            if case is not None:
                                coords["case"] = case
                            for (k, vs), gi in zip(grid_items, combo):
                                coords[k], at[k] = vs[gi], f"grid.{k}[{gi}]"
                            for k, vs in self.zip.items():
                                coords[k], at[k] = vs[zi], f"zip.{k}[{zi}]"
                            if seed is not None:
                                coords["scene.seed"], at["scene.seed"] = seed, f"seeds[{seed_i}]"
                            out.append(self._point(si, coords, at, {}))
        return out

    def _point(self, si, coords, at, overrides):
        # Order of application: set, then the case (which may override set), then
        # the swept keys, then the baseline's overrides.
        case = coords.get("case")
        case_keys = self.cases[case] if case is not None else {}
        sets = [(k, v, f"set.{k}") for k, v in self.set.items() if k not in case_keys and k not in overrides]
        sets += [(k, v, f"cases.{case}.{k}") for k, v in case_keys.items() if k not in overrides]
        sets += [(k, coords[k], at[k]) for k in at if k not in overrides]
        sets += [(k, v, f"baseline.{k}") for k, v in overrides.items()]
        return {"scene": si, "coords": coords, "at": at, "sets": sets}

    def baseline_point(self, p):
        """The point a row's ratios are taken to: the row's point with the baseline's
        keys put in ("case" swaps the case; every other key overrides last)."""
        if self.baseline is None:
            return None
        coords = dict(p["coords"])
        overrides = {k: v for k, v in self.baseline.items() if k != "case"}
        if "case" in self.baseline:
            coords["case"] = self.baseline["case"]
        for k, v in overrides.items():
            if k in coords:
                coords[k] = v
        return self._point(p["scene"], coords, p["at"], overrides)
