"""Bad specs exit 2 with one line naming the spec entry, before any point runs,
and write nothing."""
import os

import pytest

from conftest import TINY, log_lines, make_wrapper, sweep, write_spec

GOOD = {"scenes": ["default"], "set": dict(TINY), "grid": {"cache.depth.size_kb": [8, 16]},
        "zip": {"memory.latency_ns": [50, 100], "memory.bytes_per_cycle": [64, 32]}}


def variant(**changes):
    d = {k: (dict(v) if isinstance(v, dict) else v) for k, v in GOOD.items()}
    for k, v in changes.items():
        if v is None:
            d.pop(k, None)
        else:
            d[k] = v
    return d


CASES = [
    # (name, spec, words the one line must contain)
    ("unknown key path in grid", variant(grid={"cache.dept.size_kb": [8]}), ["grid.cache.dept.size_kb[0]", "unknown configuration key"]),
    ("unknown key path in set", variant(set={**TINY, "hiz.algorythm": "zmask"}), ["set.hiz.algorythm", "unknown configuration key"]),
    ("value out of range", variant(grid={"cache.depth.size_kb": [8, 0]}), ["grid.cache.depth.size_kb[1]", "out of range"]),
    ("unknown enum value in zip", variant(zip={"codec.name": ["raw", "zstd"]}), ["zip.codec.name[1]", "zstd"]),
    ("wrong type", variant(set={**TINY, "scene.spp": "four"}), ["set.scene.spp", "expected an integer, got a string"]),
    ("bad combination", variant(set={**TINY, "codec.placement": "hybrid"}, grid={"codec.name": ["depth_offset", "plane"]}),
     ["set.codec.placement", "hybrid", "codec.name=plane"]),
    ("missing scene", variant(scenes=["default", "scenes/no_such_scene.json"]), ["scenes[1]", "no such scene file"]),
    ("empty grid", variant(grid={"cache.depth.size_kb": []}), ["grid.cache.depth.size_kb", "empty list"]),
    ("unequal zip", variant(zip={"memory.latency_ns": [50, 100], "memory.bytes_per_cycle": [64]}),
     ["zip.memory.bytes_per_cycle", "1 values", "2"]),
    ("unknown spec key", variant(grids={"cache.depth.size_kb": [8]}), ["grids", "unknown spec key"]),
    ("unknown preset", variant(preset="paper9"), ["preset", "paper9", "unknown preset"]),
    ("key fixed and swept", variant(set={**TINY, "cache.depth.size_kb": 4}), ["grid.cache.depth.size_kb", "also given in set"]),
    ("baseline names an unknown key", variant(baseline={"codec.nmae": "raw"}), ["baseline.codec.nmae", "unknown configuration key"]),
    ("baseline case without cases", variant(baseline={"case": "RAW"}), ["baseline.case", "no cases"]),
    ("negative seed", variant(seeds=[1, -3]), ["seeds[1]", "non-negative"]),
    ("metrics not a list", variant(metrics="memory.bytes.total"), ["metrics", "list"]),
    ("duplicate grid value", variant(grid={"cache.depth.size_kb": [8, 8]}), ["grid.cache.depth.size_kb[1]", "twice"]),
]


@pytest.mark.parametrize("name,spec,words", CASES, ids=[c[0] for c in CASES])
def test_bad_spec_exits_2_naming_the_entry_and_writes_nothing(tmp_path, name, spec, words):
    log = str(tmp_path / "runs.log")
    wrapper = make_wrapper(tmp_path / "stochz-logged", log)
    f = write_spec(tmp_path / "spec.json", spec)
    out = tmp_path / "out"
    p = sweep(f, "--out", out, "--stochz", wrapper)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith(f"stochz: {f}: "), lines[0]
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert not out.exists()
    assert log_lines(log) == []  # no point ran


def test_malformed_yaml_names_the_line(tmp_path):
    f = tmp_path / "spec.yaml"
    f.write_text("scenes: [default]\ngrid:\n  cache.depth.size_kb: [8, 16\n")
    p = sweep(f, "--out", tmp_path / "out")
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and f"{f}: line " in p.stderr and "malformed YAML" in p.stderr
    assert not (tmp_path / "out").exists()


def test_malformed_scene_file_names_the_scene_entry(tmp_path):
    bad = tmp_path / "broken.json"
    bad.write_text('{"name": "x", "objects": [')
    f = write_spec(tmp_path / "spec.json", variant(scenes=[str(bad)]))
    p = sweep(f, "--out", tmp_path / "out")
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and "scenes[0]" in p.stderr and "JSON syntax error" in p.stderr
    assert not (tmp_path / "out").exists()


def test_missing_spec_file(tmp_path):
    p = sweep(tmp_path / "nope.yaml", "--out", tmp_path / "out")
    assert p.returncode == 2 and "nope.yaml: cannot open file" in p.stderr
    assert not (tmp_path / "out").exists()


def test_good_spec_dry_run_counts_points_and_writes_nothing(tmp_path):
    f = write_spec(tmp_path / "spec.json", variant(seeds=[1, 2], cases={"a": {}, "b": {"hiz.algorithm": "none"}},
                                                   baseline={"case": "a"}))
    p = sweep(f, "--out", tmp_path / "out", "--dry-run")
    assert p.returncode == 0, p.stderr
    # 1 scene x 2 seeds x 2 cases x 2 sizes x 2 zip entries; the baseline points are among them.
    assert "16 points, 16 runs" in p.stdout
    assert not (tmp_path / "out").exists()
