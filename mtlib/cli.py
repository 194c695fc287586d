"""Command line: ``mtlib solve | derive | reproduce`` (DESIGN.md §3).

Bad input prints one line on stderr and exits with status 2.
"""
from __future__ import annotations

import argparse
import json
import sys
import time


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse's default prints the usage too)
        sys.stderr.write(f"mtlib: error: {message}\n")
        sys.exit(2)


def _fail(message: str) -> int:
    sys.stderr.write(f"mtlib: error: {message}\n")
    return 2


def _cmd_solve(args) -> int:
    from .api import solve

    res = solve(phi=args.phi, eps=args.eps, eta=args.eta, medium=args.medium, us=args.us,
                geometric=args.geometric, method=args.method, tol=args.tol)
    summary = res.summary()
    if args.json:
        print(json.dumps(summary))
    else:
        for k, val in summary.items():
            print(f"{k:>20}: {val}")
    return 0


def _cmd_derive(args) -> int:
    from .symbolic import asymptotic_results

    results = {k: str(v) for k, v in asymptotic_results().items()}
    if args.json:
        print(json.dumps(results))
    else:
        for k, val in results.items():
            print(f"{k:>14} = {val}")
    return 0


def _cmd_reproduce(args) -> int:
    from .reproduce import reproduce

    t0 = time.perf_counter()
    made = reproduce(pattern=args.only)
    print(f"reproduced {len(made['notebooks'])} notebooks in {time.perf_counter() - t0:.1f} s")
    print(f"figures: {made['figures']}\nresults: {made['results']}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="mtlib", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    s = sub.add_parser("solve", help="solve one problem (full numerics, variational or asymptotic)")
    s.add_argument("--phi", type=float, required=True, help="load f/f0 (>= 0)")
    s.add_argument("--eps", type=float, required=True, help="longitudinal coupling α∥/α⊥ (>= 0)")
    s.add_argument("--eta", type=float, default=None, help="quartic nonlinearity (> 0)")
    s.add_argument("--medium", default="quartic", help="quartic | stiffening | a SymPy expression in u")
    s.add_argument("--us", type=float, default=None, help="strain-stiffening scale (> 0)")
    s.add_argument("--geometric", action="store_true", help="exact shortening √(1+u'²) − 1")
    s.add_argument("--method", default="newton", help="newton | cg | lbfgs | variational | asymptotic")
    s.add_argument("--tol", type=float, default=1e-4, help="target relative accuracy")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.set_defaults(func=_cmd_solve)

    d = sub.add_parser("derive", help="the asymptotic results derived by SymPy")
    d.add_argument("--json", action="store_true", help="print one JSON object of SymPy strings")
    d.set_defaults(func=_cmd_derive)

    r = sub.add_parser("reproduce", help="execute every notebook: write figures/ and results/")
    r.add_argument("--only", default="*", help="glob of notebooks to run (default: all)")
    r.set_defaults(func=_cmd_reproduce)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, NotImplementedError) as exc:
        return _fail(str(exc).splitlines()[0] if str(exc) else type(exc).__name__)


if __name__ == "__main__":
    sys.exit(main())
