"""``wbc study list`` and ``wbc study run NAME [--jobs N] [--out DIR] [--set PARAM=VALUE ...]``.

``list`` prints every registered study (:data:`wbc.studies.registry.STUDIES`, the packs' ones
included) with its description and its parameters, their defaults and units; ``run`` validates
the parameters, runs the study on the Dask layer into ``DIR`` (default ``runs/studies/NAME``, a
study folder: never a folder of the user's, see :func:`wbc.runs.rundir.claim_study_dir`) and
prints its summary. Running it again with the same ``DIR`` and parameters computes nothing
new.

This module is imported by ``wbc --help``: the studies, NumPy and pydantic are imported only
when a command runs.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from wbc.core.errors import OptionError

DEFAULT_FOLDER = Path("runs") / "studies"
"""Where ``wbc study run NAME`` writes without ``--out``: ``runs/studies/NAME``."""


class SetError(OptionError):
    """A ``--set PARAM=VALUE`` of ``wbc study run`` that is not an assignment."""

    option = "--set"


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``wbc study`` (``list`` and ``run``) to the command's sub-parsers."""
    s = subparsers.add_parser("study", help="registered studies: `wbc study list`, `run NAME`")
    ss = s.add_subparsers(dest="study_command", required=True)
    ls = ss.add_parser("list", help="the registered studies with their parameters and units")
    ls.set_defaults(func=run)
    r = ss.add_parser(
        "run",
        help="run a registered study and write its dataset, summary and report",
        description="Run the study NAME (see `wbc study list`) on a local Dask cluster and write "
        "results.parquet, summary.md, numbers.json, its figures and report.html into --out.",
    )
    r.add_argument("name", metavar="NAME", help="registered study name")
    r.add_argument("--jobs", type=int, default=None,
                   help="worker processes of the local cluster (default one per core)")  # fmt: skip
    r.add_argument("--out", default=None, help="study folder (default runs/studies/NAME)")
    r.add_argument("--set", action="append", default=[], metavar="PARAM=VALUE",
                   help="a parameter of the study (YAML value), e.g. duration=4")  # fmt: skip
    r.add_argument("--quiet", action="store_true", help="no progress")
    r.set_defaults(func=run)
    return s


def parse_params(name: str, study: Any, assignments: list[str]) -> Any:
    """The study's ``Params`` from ``PARAM=VALUE`` texts (each value YAML).

    Raises:
        WbcError: no ``=``, a parameter given twice, an unknown parameter (with "did you
            mean") or a value the parameter refuses.
    """
    from wbc.core.safe_yaml import parse_yaml
    from wbc.core.spec import validate

    values: dict[str, Any] = {}
    for text in assignments:
        key, eq, value = text.partition("=")
        key = key.strip()
        if not eq or not key:
            raise SetError(text, "expected PARAM=VALUE")
        if key in values:
            raise SetError(text, f"{key} is given twice")
        values[key] = parse_yaml(value, f"--set {key}")
    return validate(study.Params, values, f"study {name} --set")


def _list() -> int:
    from wbc.studies.registry import STUDIES

    items = STUDIES.items()
    width = max((len(n) for n, _ in items), default=0)
    for name, study in items:
        print(f"{name:<{width}}  {study.description}".rstrip())
        for param, info in study.Params.model_fields.items():
            default = "required" if info.is_required() else f"default {json.dumps(info.default)}"
            print(f"    {param}: {info.description or ''} ({default})")
    return 0


def _run(args: argparse.Namespace) -> int:
    from wbc.core.exit_codes import EXIT_OK, EXIT_RUNS_FAILED
    from wbc.runs.rundir import claim_study_dir, slug
    from wbc.studies.registry import STUDIES

    study = STUDIES.get(args.name)
    params = parse_params(args.name, study, args.set)
    out = Path(args.out) if args.out is not None else DEFAULT_FOLDER / slug(args.name)
    claim_study_dir(out, args.name)  # a folder of the user's is refused before any work
    print(f"study {args.name} into {out}", file=sys.stderr)
    result = study().run(params, out, jobs=args.jobs, progress=not args.quiet)
    summary = out / "summary.md"
    if summary.is_file():
        print(summary.read_text(encoding="utf-8"))
    print(f"files: {', '.join(p.name for p in result.files)}; report: {out / 'report.html'}")
    return EXIT_RUNS_FAILED if result.failed else EXIT_OK


def run(args: argparse.Namespace) -> int:
    """Run ``wbc study list`` or ``wbc study run``; returns the exit code."""
    return _list() if args.study_command == "list" else _run(args)
