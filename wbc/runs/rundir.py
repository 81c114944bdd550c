"""The run directory: the resolved scenario, the time series, the metrics and its writers' files.

Called by :func:`wbc.viz.artifacts.write_run` (which adds the figures, the replay and the
report) after :func:`wbc.runs.runner.run`; the loop itself writes nothing. Nothing of a user's
is ever replaced:

- a run directory carries a mark, the manifest :data:`MARK` (written first), and ``wbc``
  replaces only a folder that carries it (or an empty one); any other existing folder is
  refused before the run (:func:`check_out_dir`), with exit 2 and the reason;
- the default folder is ``runs/<slug>``, the slug a safe file name made from the scenario's
  name (:func:`default_out_dir`): no name can point outside ``runs/``;
- the run directory is written whole into a temporary folder beside it and then swapped into
  place, so a crash never leaves a half-written file under the final name and a rerun never
  mixes old and new files; a Ctrl-C or SIGTERM while writing finishes the essential files
  (scenario, time series, metrics, report), skips the figures and the replay, and is acted on
  once the folder is in place; if the swap itself fails, the new results are kept under a
  visible name beside it and the message says where.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING

from wbc.core.errors import WbcError
from wbc.core.interrupts import HeldSignals

if TYPE_CHECKING:
    from wbc.runs.runner import RunRecord

MARK = "wbc-run.json"
"""The manifest that marks a folder as a run directory written by wbc."""

RUNS_FOLDER = Path("runs")
"""Where a run goes when no ``--out`` is given: ``runs/<slug of the scenario's name>``."""

SLUG_MAX = 100
"""Longest default folder name [characters]."""

_TEMP_SUFFIX = len(".writing-") + 8 + 1
"""What the temporary folders beside a run directory add to its name [bytes]: the leading dot,
the tag and the random part of :func:`tempfile.mkdtemp`."""


class OutputError(WbcError):
    """The run directory cannot be written where asked.

    Attributes:
        path: the requested directory.
        cause: why not.
    """

    def __init__(self, path: str | Path, cause: str):
        self.path, self.cause = Path(path), cause
        super().__init__(f"--out {path}: {cause}")


def slug(name: str) -> str:
    """A safe folder name made from a scenario's name.

    Letters, digits and ``. _ - , = +`` are kept (a sweep's labels, ``rate_hz=50,k=2``), every
    other run of characters (a slash, a NUL, spaces) becomes one ``_``; leading dots and
    underscores are dropped, so the slug is never ``.``, ``..`` or hidden; at most
    :data:`SLUG_MAX` characters; ``run`` if nothing is left.
    """
    text = re.sub(r"[^A-Za-z0-9._,=+-]+", "_", name).lstrip("._")[:SLUG_MAX].rstrip("._")
    return text or "run"


def default_out_dir(scenario_name: str) -> Path:
    """``runs/<slug>``: where a run goes when no ``--out`` is given."""
    return RUNS_FOLDER / slug(scenario_name)


def is_run_dir(path: str | Path) -> bool:
    """Whether ``path`` is a folder that carries the run-directory mark :data:`MARK`."""
    mark = Path(path) / MARK
    try:
        return mark.is_file() and json.loads(mark.read_text()).get("wbc_run") == 1
    except (OSError, ValueError, AttributeError):
        return False


def _is_empty_dir(path: Path) -> bool:
    try:
        return not any(os.scandir(path))
    except OSError:
        return False


def _check_name(out: str | Path) -> Path:
    """The checks every output folder passes: a name, no NUL, a length that fits, no link."""
    text = os.fspath(out)
    if not text.strip():
        raise OutputError(text, "is empty: give the folder to write into")
    if "\0" in text:
        raise OutputError(repr(text), "contains a NUL character")
    out = Path(text)
    if out.name in ("", ".", ".."):
        raise OutputError(out, "names no new folder: give a folder to create or a run to replace")
    try:
        name_max = os.pathconf(out.parent if out.parent.is_dir() else ".", "PC_NAME_MAX")
    except (OSError, ValueError):
        name_max = 255
    size = len(os.fsencode(out.name))
    if size + _TEMP_SUFFIX > name_max:
        raise OutputError(
            out, f"its name is {size} bytes long; at most {name_max - _TEMP_SUFFIX} fit here"
        )
    if out.is_symlink():
        raise OutputError(out, "is a symbolic link: give the folder itself")
    return out


def _make_parent(out: Path) -> None:
    """Create ``out``'s parent if missing and check that it is writable."""
    parent = out.parent
    for p in (parent, *parent.parents):
        if p.exists():
            if not p.is_dir():
                raise OutputError(out, f"{p} is a file, not a directory")
            break
    try:
        parent.mkdir(parents=True, exist_ok=True)
        probe = tempfile.mkdtemp(prefix=f".{out.name}.check-", dir=parent)
        os.rmdir(probe)
    except OSError as exc:
        raise OutputError(out, f"cannot write there ({exc.strerror or exc})") from exc


def check_out_dir(out: str | Path) -> Path:
    """Check, before a run, that ``out`` can become its run directory.

    It may not exist yet; it may be a run directory (:func:`is_run_dir`) or an empty folder,
    which the run replaces whole; anything else that exists is refused: a file, a folder of
    the user's (however small), a symbolic link, the current folder or one that holds it. Its
    name must be a valid file name with room for the temporary folder beside it, and its
    parent must be writable (it is created if missing).

    Returns:
        ``out`` as a path.

    Raises:
        OutputError: naming the place and the cause.
    """
    try:
        out = _check_name(out)
        target, here = out.resolve(), Path.cwd().resolve()
        if target == here or target in here.parents:
            raise OutputError(out, "is the current folder or holds it: give another folder")
        if out.exists():
            if not out.is_dir():
                raise OutputError(out, "is an existing file, not a directory")
            if not (is_run_dir(out) or _is_empty_dir(out)):
                raise OutputError(
                    out,
                    f"exists and is not a wbc run directory (it has no {MARK}): wbc replaces "
                    "only its own run directories; choose another folder or move this one",
                )
    except OSError as exc:
        raise OutputError(out, f"cannot be read ({exc.strerror or exc})") from exc
    _make_parent(out)
    return out


STUDY_MARK = "wbc-study.json"
"""The manifest that marks a folder as a study's directory (compare, sweep, montecarlo)."""


def claim_study_dir(out: str | Path, study: str) -> Path:
    """Create (or take up again, to resume) a study's directory, marked by :data:`STUDY_MARK`.

    A study writes its table, figures and report into the folder and each run into a run
    directory under it; it never replaces the folder. It may be new, empty, or an earlier
    directory of a study of the same kind; a folder of the user's is refused before any work.

    Args:
        out: the study's directory (``--out``).
        study: ``compare``, ``sweep`` or ``montecarlo``.

    Returns:
        ``out`` as a path, created and marked.

    Raises:
        OutputError: naming the place and the cause.
    """
    out = _check_name(out)
    mark = out / STUDY_MARK
    try:
        if out.exists() and not out.is_dir():
            raise OutputError(out, "is an existing file, not a directory")
        if out.exists() and not _is_empty_dir(out):
            try:
                kind = json.loads(mark.read_text()).get("wbc_study")
            except (OSError, ValueError, AttributeError):
                kind = None
            if kind is None:
                raise OutputError(
                    out,
                    f"exists and is not a wbc study directory (it has no {STUDY_MARK}): choose "
                    "another folder or move this one",
                )
            if kind != study:
                raise OutputError(out, f"holds a {kind} study, not a {study} study")
            return out
    except OSError as exc:
        raise OutputError(out, f"cannot be read ({exc.strerror or exc})") from exc
    _make_parent(out)
    try:
        out.mkdir(exist_ok=True)
        mark.write_text(json.dumps({"wbc_study": study}, indent=2) + "\n")
    except OSError as exc:
        raise OutputError(out, f"cannot write there ({exc.strerror or exc})") from exc
    return out


def _manifest(**fields: object) -> str:
    from wbc import __version__

    now = datetime.now(timezone.utc).isoformat(timespec="seconds")
    manifest = {"wbc_run": 1, "wbc_version": __version__, **fields, "written_utc": now}
    return json.dumps(manifest, indent=2) + "\n"


def start_run_dir(out: str | Path, scenario_text: str) -> Path:
    """Make a run directory that holds only its mark and its scenario, before the run.

    A study's worker reads the scenario from there, so that an error names a file there is to
    read and to run again; :func:`write_run` replaces the folder with the run's results.

    Raises:
        OutputError: as :func:`check_out_dir`.
    """
    out = check_out_dir(out)
    try:
        out.mkdir(exist_ok=True)
        (out / MARK).write_text(_manifest(status="started"))
        (out / "scenario.yaml").write_text(scenario_text, encoding="utf-8")
    except OSError as exc:
        raise OutputError(out, f"cannot write there ({exc.strerror or exc})") from exc
    return out


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _remove_tree(path: Path) -> bool:
    """Remove a folder wbc wrote, read-only parts included; whether it is gone."""

    def allow_and_retry(function, name, _exc) -> None:
        with contextlib.suppress(OSError):
            os.chmod(os.path.dirname(name), 0o700)
            os.chmod(name, 0o700)
            function(name)

    shutil.rmtree(path, onerror=allow_and_retry)
    return not path.exists()


def _visible_free_name(out: Path, tag: str) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    for k in range(1000):
        candidate = out.with_name(f"{out.name}.{tag}-{stamp}" + (f"-{k}" if k else ""))
        if not candidate.exists():
            return candidate
    raise OutputError(out, f"no free name for the {tag} folder beside it")


def _swap_into_place(tmp: Path, out: Path) -> None:
    """Move the written folder ``tmp`` to ``out``, replacing a run directory there."""
    old = None
    if out.exists():
        # renamed within its parent (a move to another parent needs write access to the folder
        # itself), onto an empty folder made for it: atomic, and the name is unique
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
        try:
            os.replace(out, old)
        except OSError as exc:
            os.rmdir(old)
            kept = _visible_free_name(out, "new")
            os.replace(tmp, kept)
            raise OutputError(
                out,
                f"the earlier run there cannot be moved ({exc.strerror or exc}); "
                f"this run's results are in {kept}",
            ) from exc
    try:
        os.replace(tmp, out)
    except OSError as exc:
        kept = _visible_free_name(out, "new")
        os.replace(tmp, kept)
        if old is not None:
            os.replace(old, out)
        raise OutputError(
            out, f"cannot be written ({exc.strerror or exc}); this run's results are in {kept}"
        ) from exc
    if old is not None and not _remove_tree(old):
        kept = _visible_free_name(out, "previous")
        os.replace(old, kept)
        print(f"warning: the earlier run could not be removed; it is in {kept}", file=sys.stderr)


@dataclass(frozen=True)
class RunFileWriter:
    """Writes more files of a run into its (temporary) run directory: ``write(folder, record)``.

    The run directory imports none of its writers: the caller gives them
    (:func:`wbc.viz.artifacts.write_run` gives the figures, the replay and the report).

    Attributes:
        write: the writer.
        skipped_when_interrupted: a slow writer that a Ctrl-C or SIGTERM during the writing
            skips (the figures, the replay), so that the essential files are in place soon.
    """

    write: Callable[[Path, RunRecord], None]
    skipped_when_interrupted: bool = False


def write_run_dir(
    record: RunRecord,
    out: str | Path,
    writers: Sequence[RunFileWriter | Callable[[Path, RunRecord], None]] = (),
) -> Path:
    """Write the mark, the scenario, the time series and the metrics, then each writer's files.

    Everything is written into a temporary folder beside ``out``, which then replaces ``out``
    (an earlier run directory there is removed whole; any other folder is refused).

    Args:
        record: the finished (or stopped, or interrupted) run.
        out: the run directory.
        writers: more writers of the run's files, called in order after the metrics; a plain
            callable is a writer that is never skipped.

    Returns:
        The run directory.

    Raises:
        OutputError: ``out`` cannot be written (checked again: it may have changed during the
            run).
        KeyboardInterrupt: a Ctrl-C came while writing; the run directory is in place.
    """
    out = check_out_dir(out)
    writers = [w if isinstance(w, RunFileWriter) else RunFileWriter(w) for w in writers]
    with HeldSignals(
        "finishing the run directory (the time series, metrics and report)"
    ) as signals:
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.writing-", dir=out.parent))
        os.chmod(tmp, 0o777 & ~_umask())  # a folder like any other once in place, not 0700
        try:
            mark = _manifest(status="written", scenario=record.scenario.name, solver=record.solver)
            (tmp / MARK).write_text(mark)
            (tmp / "scenario.yaml").write_text(record.scenario.to_yaml())
            from wbc.core.timeseries import write_parquet  # pyarrow: only when writing

            write_parquet(tmp / "timeseries.parquet", record.columns)
            text = json.dumps(record.metrics, indent=2, sort_keys=False) + "\n"
            (tmp / "metrics.json").write_text(text)
            for writer in writers:
                if not (writer.skipped_when_interrupted and signals.received is not None):
                    writer.write(tmp, record)
            _swap_into_place(tmp, out)
        except BaseException:
            if tmp.exists():
                _remove_tree(tmp)
            raise
    return out
