"""The command-line options that pick a suite's cases, shared by the bench scripts."""

from __future__ import annotations

import argparse

from room_segmentation.evaluation.commands import _params
from room_segmentation.evaluation.suites import SUITES, build_suite


def add_case_arguments(ap: argparse.ArgumentParser, suite: str, maps: str | None) -> None:
    """``--suite``, ``--maps`` (None: all), ``--data``, ``--config`` and ``--param``."""
    ap.add_argument('--suite', default=suite, choices=SUITES)
    ap.add_argument('--maps', default=maps,
                    help='comma-separated case names of the suite'
                    + ('' if maps else ' (default: all)'))
    ap.add_argument('--data', default=None, help='data folder of the map suites')
    ap.add_argument('--config', default=None, help='parameters YAML (default: the defaults)')
    ap.add_argument('--param', action='append', default=[], metavar='NAME=VALUE')


def chosen_cases(ap: argparse.ArgumentParser, args: argparse.Namespace, **suite_options):
    """(params, cases): the parameters and the named cases of the suite, in the given order.

    An unknown case name is an argparse error (one line, exit status 2).
    """
    params = _params(args)
    cases = {c.name: c for c in build_suite(args.suite, args.data, **suite_options)}
    wanted = [m for m in args.maps.split(',') if m] if args.maps else list(cases)
    for name in wanted:
        if name not in cases:
            ap.error(f'unknown case {name!r}; the {args.suite} suite has {", ".join(cases)}')
    return params, [cases[name] for name in wanted]
