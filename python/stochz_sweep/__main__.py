"""Command line of `stochz sweep` (the C++ binary hands over to this module).

    stochz sweep SPEC --out DIR [--workers N] [--scheduler tcp://HOST:PORT] [--dry-run]
    stochz sweep plot DIR --x KEY --y METRIC [--by KEY] [--pareto METRIC2] [--logx] [--logy]

Exit codes as for stochz: 0 done, 2 bad input (one line naming the file and the
entry, before any point runs, nothing written), 1 internal error, 130 interrupted.
"""
import argparse
import os
import sys
import traceback

from .spec import SpecError


class ArgError(Exception):
    pass


class Parser(argparse.ArgumentParser):
    def error(self, message):
        raise ArgError(message)


def _stochz(args):
    s = args.stochz or os.environ.get("STOCHZ_BINARY")
    if not s:
        raise SpecError("command line", "--stochz", "no stochz binary given (run this as `stochz sweep`)")
    if not os.access(s, os.X_OK):
        raise SpecError(s, "", "not an executable stochz binary")
    return os.path.abspath(s)


def main(argv):
    pre = Parser(add_help=False)
    pre.add_argument("--stochz")
    known, rest = pre.parse_known_args(argv)
    if rest[:1] == ["plot"]:
        ap = Parser(prog="stochz sweep plot")
        ap.add_argument("dir")
        ap.add_argument("--x", required=True)
        ap.add_argument("--y", required=True)
        ap.add_argument("--by")
        ap.add_argument("--pareto")
        ap.add_argument("--logx", action="store_true")
        ap.add_argument("--logy", action="store_true")
        a = ap.parse_args(rest[1:])
        from .plot import plot
        for path in plot(a.dir, a.x, a.y, a.by, a.pareto, a.logx, a.logy):
            print(path)
        return 0
    ap = Parser(prog="stochz sweep")
    ap.add_argument("spec")
    ap.add_argument("--out", required=True)
    ap.add_argument("--workers", type=int)
    ap.add_argument("--scheduler")
    ap.add_argument("--dry-run", action="store_true")
    a = ap.parse_args(rest)
    if a.workers is not None and a.workers < 1:
        raise ArgError("--workers: expected a positive number of worker processes")
    if a.workers is not None and a.scheduler:
        raise ArgError("--workers: an existing cluster (--scheduler) has the workers it has")
    if os.path.exists(a.out) and not os.path.isdir(a.out):
        raise SpecError(a.out, "--out", "exists and is not a folder")
    stochz = _stochz(known)
    from .spec import Spec, read_spec
    from .plan import Plan
    spec = Spec(a.spec, read_spec(a.spec))
    plan = Plan(spec, stochz)
    if a.dry_run:
        print(f"{a.spec}: ok, {len(plan.points)} points, {len(plan.runs)} runs "
              f"(scenes: {', '.join(spec.scenes)})")
        return 0
    from .engine import run
    workers = a.workers or len(os.sched_getaffinity(0))
    return run(plan, a.out, workers, a.scheduler, stochz)


def entry():
    try:
        sys.exit(main(sys.argv[1:]))
    except SpecError as e:
        print(f"stochz: {e}".replace("\n", " "), file=sys.stderr)
        sys.exit(2)
    except ArgError as e:
        print(f"stochz: command line: {e}".replace("\n", " "), file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print("\nstochz: sweep: interrupted", file=sys.stderr)
        sys.exit(130)
    except Exception:  # noqa: BLE001 - a bug: say so, with the trace, exit 1
        print("stochz: internal error in the sweep tool:", file=sys.stderr)
        traceback.print_exc()
        sys.exit(1)


if __name__ == "__main__":
    entry()
