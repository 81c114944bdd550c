"""``wbc copy NAME [DEST]``: a bundled scenario, stack or robot as a file of your own to edit.

The copy is the bundled text as it is, comments included, with two changes that keep it
working outside the package: its ``$schema`` line names the installed schema by absolute path
(the bundled line is relative to the bundled folder), and a robot's URDF given as a file
beside it is copied beside the copy. Nothing existing is overwritten.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from wbc.core.errors import UnknownName, WbcError
from wbc.core.exit_codes import EXIT_OK

KIND_OF_FOLDER = {"scenarios": "scenario", "tasks": "stack", "robots": "robot"}
"""The bundled folders and the kind of declaration each holds (the schema's kind)."""


def find_bundled(name: str) -> tuple[str, Path]:
    """The bundled file of a bare name: ``(folder, path)``.

    Raises:
        WbcError: the name is in more than one folder (say which with ``scenarios/NAME``).
        UnknownName: no bundled declaration has that name; the message lists them.
    """
    from wbc.bundled import bundled_dir, bundled_names

    folder, _, bare = name.rpartition("/")
    folders = [folder] if folder in KIND_OF_FOLDER else list(KIND_OF_FOLDER)
    if folder and folder not in KIND_OF_FOLDER:
        raise WbcError(f"{name}: give a bundled name, or scenarios/NAME, tasks/NAME, robots/NAME")
    bare = bare.removesuffix(".yaml")
    found = [(f, bundled_dir(f) / f"{bare}.yaml") for f in folders if bare in bundled_names(f)]
    if len(found) > 1:
        which = ", ".join(f"{f}/{bare}" for f, _ in found)
        raise WbcError(f"{name} is bundled more than once: say which ({which})")
    if not found:
        known = sorted({n for f in folders for n in bundled_names(f)})
        raise UnknownName("bundled declaration", bare, known)
    return found[0]


def _copy_text(text: str, kind: str) -> str:
    from wbc.cli.schema import bundled_schema_path, schema_line

    line = f"# yaml-language-server: $schema={bundled_schema_path(kind).as_posix()}"
    first, sep, rest = text.partition("\n")
    if first.strip() == schema_line(kind):
        return line + sep + rest
    return text


def copy_bundled(name: str, dest: str | Path | None = None) -> list[Path]:
    """Copy a bundled declaration to ``dest``: a new file, or a folder for ``NAME.yaml``.

    A ``dest`` that ends with a slash is a folder, created if missing.

    Returns:
        The files written (the YAML, and a robot's URDF file if it names one beside it).

    Raises:
        WbcError: a file of that name exists already, or cannot be written.
    """
    import yaml

    folder, source = find_bundled(name)
    kind = KIND_OF_FOLDER[folder]
    target = Path(dest) if dest is not None else Path(source.name)
    if target.is_dir() or str(dest).endswith(("/", "\\")):  # a folder, maybe still to create
        target = target / source.name
    files = [(source, target, _copy_text(source.read_text(), kind))]
    if kind == "robot":
        urdf = (yaml.safe_load(source.read_text()).get("urdf") or {}).get("file")
        if isinstance(urdf, str) and not Path(urdf).is_absolute():
            src = source.parent / urdf
            files.append((src, target.parent / urdf, src.read_text()))
    for _, to, _ in files:
        if to.exists() or to.is_symlink():
            raise WbcError(f"{to}: exists already; wbc copy overwrites nothing (give another name)")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        for _, to, text in files:
            with open(to, "x", encoding="utf-8") as f:  # "x": never over a file made meanwhile
                f.write(text)
    except OSError as exc:
        raise WbcError(f"{target}: cannot write there ({exc.strerror or exc})") from exc
    return [to for _, to, _ in files]


def _cmd_copy(args: argparse.Namespace) -> int:
    written = copy_bundled(args.name, args.dest)
    for path in written:
        print(path)
    print(f"edit it, then check it with: wbc validate {written[0]}", file=sys.stderr)
    return EXIT_OK
