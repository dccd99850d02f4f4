"""From a checked spec to the runs a sweep needs, validated by the C++ binary.

Every point (and every baseline point) is resolved by one `stochz validate
--points` process: the same layering and checks as `stochz run`, so a spec that
passes here runs with exactly the configuration hashed here. A point's identity
(its run folder) is the hash of that resolved configuration, the scene file's
content and the stochz build (docs/SWEEPS.md).
"""
import hashlib
import json
import os
import subprocess
import tempfile

from .spec import SpecError, set_arg


def sha256_file(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def stochz_identity(stochz):
    """The build a run belongs to: its --version line and a hash of the executable,
    so a rebuilt model never reuses another build's results."""
    try:
        p = subprocess.run([stochz, "--version"], capture_output=True, text=True, timeout=60)
    except OSError as e:
        raise SpecError(stochz, "", f"cannot run the stochz binary ({e.strerror})")
    if p.returncode != 0:
        raise RuntimeError(f"{stochz} --version exited {p.returncode}: {p.stderr.strip()}")
    return f"{p.stdout.strip()} sha256:{sha256_file(stochz)}"


def point_hash(config, scene_id, identity):
    text = json.dumps({"config": config, "scene": scene_id, "stochz": identity},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def describe(spec, p):
    parts = [f"scene {spec.scenes[p['scene']]}"]
    parts += [f"{k}={json.dumps(v) if not isinstance(v, str) else v}" for k, v in p["coords"].items()]
    return ", ".join(parts)


def _attribute(spec, p, message, npoints):
    """Names the spec entry behind a C++ error line ("file: field: what")."""
    parts = message.split(": ", 2)
    if len(parts) == 3:
        src, field, what = parts
    else:
        src, field, what = "", "", message
    if src == "--preset":
        return "preset", f"{field}: {what}"
    for key, _, entry in p["sets"]:
        if key == field or key.startswith(field + ".") and field:
            text = what if key == field else f"{field}: {what}"
            if npoints > 1:
                text += f" (point: {describe(spec, p)})"
            return entry, text
    # A combination the config rejects on a key no entry gave (a default).
    return "point " + describe(spec, p), f"{field}: {what}" if field else what


class Run:
    """One simulation: a distinct resolved configuration on a scene."""

    def __init__(self, hash_, scene_file, preset, sets, config):
        self.hash, self.scene_file, self.preset, self.sets, self.config = hash_, scene_file, preset, sets, config

    def argv(self, stochz):
        a = [stochz, "run", "--quiet"]
        if self.scene_file:
            a += ["--scene", self.scene_file]
        if self.preset:
            a += ["--preset", self.preset]
        for s in self.sets:
            a += ["--set", s]
        return a


class Plan:
    """The points of a spec, each with its run hash (and its baseline's), and the runs."""

    def __init__(self, spec, stochz):
        self.spec, self.stochz = spec, stochz
        self.identity = stochz_identity(stochz)
        pts = spec.points()
        bpts = [spec.baseline_point(p) for p in pts] if spec.baseline else []

        # One validation entry per distinct (scene, preset, --set list).
        entries, index, owners = [], {}, []
        for p in pts + bpts:
            sets = [set_arg(k, v) for k, v, _ in p["sets"]]
            key = (p["scene"], tuple(sets))
            if key not in index:
                index[key] = len(entries)
                entries.append({"preset": spec.preset or "", "sets": sets})
                owners.append(p)
            p["_v"] = index[key]
            p["_argv_sets"] = sets

        scenes = [f if f else "default" for f in spec.scene_files]
        with tempfile.TemporaryDirectory(prefix="stochz-sweep-check-") as tmp:
            f = os.path.join(tmp, "points.json")
            with open(f, "w") as fh:
                json.dump({"scenes": scenes, "points": entries}, fh)
            proc = subprocess.run([stochz, "validate", "--points", f], capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"stochz validate --points exited {proc.returncode}: {proc.stderr.strip()}")
        scene_lines, point_lines = {}, {}
        for line in proc.stdout.splitlines():
            d = json.loads(line)
            if "scene" in d:
                scene_lines[d["scene"]] = d
            else:
                point_lines[d["point"]] = d
        for i, s in enumerate(spec.scenes):
            if "error" in scene_lines[i]:
                raise SpecError(spec.path, f"scenes[{i}]", scene_lines[i]["error"])
        self.scene_info = [scene_lines[i] for i in range(len(spec.scenes))]
        for p in pts + bpts:
            d = point_lines[p["_v"]]
            if "error" in d:
                entry, what = _attribute(spec, p, d["error"], len(pts))
                raise SpecError(spec.path, entry, what)

        scene_ids = [sha256_file(f) if f else "embedded" for f in spec.scene_files]
        self.runs = {}
        for p in pts + bpts:
            cfg = point_lines[p["_v"]]["config"]
            h = point_hash(cfg, scene_ids[p["scene"]], self.identity)
            p["hash"] = h
            if h not in self.runs:
                self.runs[h] = Run(h, spec.scene_files[p["scene"]], spec.preset, p["_argv_sets"], cfg)
        for p, b in zip(pts, bpts):
            p["baseline_hash"] = b["hash"]
        self.points = pts
