#!/usr/bin/env python3
"""The Paper I-III tables of docs/RESULTS.md: a thin caller of scripts/results.py,
which runs the sweeps docs/sweeps/paper{1,2,3}*.yaml with `stochz sweep`.

    python3 scripts/results-codecs.py [--jobs N] [--only paper1,paper2,paper3]
"""
import os
import sys

args = ["--workers" if a == "--jobs" else a for a in sys.argv[1:]]
if "--only" not in args:
    args = ["--only", "paper1,paper2,paper3"] + args
here = os.path.dirname(os.path.abspath(__file__))
os.execv(sys.executable, [sys.executable, os.path.join(here, "results.py")] + args)
