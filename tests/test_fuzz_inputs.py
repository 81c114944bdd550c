"""Fuzzed declarations: any mutation of a bundled scenario, stack or robot file ends cleanly.

Hypothesis mutates every bundled file of each kind (``scenarios/*.yaml``, ``tasks/*.yaml``,
``robots/*.yaml``): keys deleted, unknown or misspelt keys added, values of the wrong type,
NaN, infinities, huge, tiny, negative and zero numbers, lists of the wrong length, duplicate
keys, YAML tags, alias bombs, deep nesting, bytes that are not UTF-8, control characters,
truncated or oversized files, and robots whose URDF is missing or not a URDF. Scenarios are also
fuzzed through a mutated robot or stack file of their own and through ``--set`` values.

Every input goes through ``wbc validate`` in this process and must end with exit 0 or 2, no
exception escaping :func:`wbc.cli.main.main`, and at most one line per error (:data:`MAX_LINES`) of
at most :data:`MAX_CHARS` characters on stderr (not counting the paths of the files). Profiles
(``tests/conftest.py``): ``ci``, the default, runs a few hundred derandomized examples per kind;
``pytest --hypothesis-profile=long tests/test_fuzz_inputs.py`` runs 10,000 per kind.
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
import re
import shutil
import tempfile
import warnings
from pathlib import Path

import pytest
import yaml
from hypothesis import given, note
from hypothesis import strategies as st

from wbc.bundled import bundled_dir
from wbc.cli.main import main
from wbc.core.errors import MAX_ERRORS
from wbc.core.safe_yaml import MAX_BYTES
from wbc.runs.scenario import load_scenario

MAX_CHARS = 300
"""Longest line on stderr, paths of files left out [characters]."""
MAX_LINES = MAX_ERRORS + 1
"""Most lines on stderr: one per error of the declaration, and one that counts the others."""

FILES = {
    "scenario": sorted(bundled_dir("scenarios").glob("*.yaml")),
    "stack": sorted(bundled_dir("tasks").glob("*.yaml")),
    "robot": sorted(bundled_dir("robots").glob("*.yaml")),
}
ROBOT_DIR = bundled_dir("robots")
URDFS = sorted(ROBOT_DIR.glob("*.urdf"))


def _scenario_parts(path: Path) -> tuple[str, Path]:
    """The robot name and the stack file of a bundled scenario."""
    scenario = load_scenario(path)
    return scenario.spec.robot, Path(scenario.stack_file)


def _has_overrides(path: Path) -> bool:
    """Whether the scenario or one it extends replaces values with ``overrides``."""
    doc = yaml.safe_load(path.read_text())
    if doc.get("overrides"):
        return True
    base = doc.get("extends")
    return base is not None and _has_overrides(bundled_dir("scenarios") / f"{base}.yaml")


PARTS = {path: _scenario_parts(path) for path in FILES["scenario"]}
OVERRIDING = {path for path in FILES["scenario"] if _has_overrides(path)}
SCENARIO_OF_STACK = {stack: path for path, (_, stack) in sorted(PARTS.items(), reverse=True)}

# --- values ----------------------------------------------------------------------------------

SPECIAL_FLOATS = [math.nan, math.inf, -math.inf, 1e308, -1e308, 1e300, -1e300, 1e20, -1e20,
                  1e9, 1e-300, 5e-324, -1e-9, -1.0, -0.0, 0.0, 0.5]  # fmt: skip
SPECIAL_INTS = [0, -1, 1, 2, 3, 7, -(2**63), 2**63 - 1, 10**9, -(10**9)]
WRONG_TYPES = ["", "text", "1,5", "nan", ".inf", True, False, None, [], {}, [1.0, 2.0],
               {"a": 1}, [[1.0]], [None], "x" * 5000, [0.0] * 20000, list(range(7))]  # fmt: skip

values = st.one_of(
    st.sampled_from(SPECIAL_FLOATS),
    st.sampled_from(SPECIAL_INTS),
    st.sampled_from(WRONG_TYPES),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(2**63), 2**63 - 1),
    st.text(max_size=20),
    st.lists(st.sampled_from(SPECIAL_FLOATS), max_size=8),
).map(copy.deepcopy)
"""A value put in place of another (a copy: later changes must not reach the constants)."""

FACTORS = [-1.0, 0.0, 1e-12, 1e-6, 1e6, 1e12, 1e300, -1e300, math.nan, math.inf]
TAGS = ["!!binary", "!!python/object:object", "!!python/name:os.system", "!custom", "!!set",
        "!!omap", "!!timestamp", "!!int", "!!float", "!!bool", "!!null", "!!str", "!!seq",
        "!!map", "!"]  # fmt: skip
BAD_BYTES = [b"\xff", b"\xfe\xff", b"\xc3", b"\x80", b"\xe2\x82", b"\xed\xa0\x80", b"\xf8\x88"]
CONTROL = ["\x00", "\x07", "\x1b", "\x7f", "\ufffe", "\ud800"]
NOT_URDF = [b"", b"not xml at all", b"<robot name='x'/>", b"<?xml version='1.0'?><html/>",
            b"<robot name='r'><link name='a'/><joint name='j' type='revolute'><parent link='a'/>"
            b"<child link='missing'/></joint></robot>",
            b"<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='teleport'>"
            b"<parent link='a'/><child link='b'/></joint></robot>",
            b"<robot name='r'><link name='a'><inertial><mass value='nan'/></inertial></link>"
            b"</robot>"]  # fmt: skip


def _key_paths(node, prefix=()):
    """Every place in a parsed document: tuples of keys and indices."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append((*prefix, k))
            out += _key_paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append((*prefix, i))
            out += _key_paths(v, (*prefix, i))
    return out


def _get(node, path):
    for p in path:
        node = node[p]
    return node


def _misspell(draw, key: str) -> str:
    if not key:
        return "x"
    i = draw(st.integers(0, len(key) - 1))
    how = draw(st.sampled_from(["drop", "double", "swap", "upper", "replace", "append"]))
    if how == "drop" and len(key) > 1:
        return key[:i] + key[i + 1 :]
    if how == "double":
        return key[:i] + key[i] + key[i:]
    if how == "swap" and i + 1 < len(key):
        return key[:i] + key[i + 1] + key[i] + key[i + 2 :]
    if how == "upper":
        return key.upper()
    if how == "replace":
        return key[:i] + draw(st.sampled_from("aeiouxz_")) + key[i + 1 :]
    return key + draw(st.sampled_from(["s", "_hz", "_", "2"]))


def mutate_tree(draw, doc):
    """One structural change of a parsed document, in place (the document may be replaced)."""
    paths = _key_paths(doc)
    op = draw(st.sampled_from(["delete", "add", "replace", "scale", "resize"]))
    if not paths or op == "add":
        holders = [()] + [p for p in paths if isinstance(_get(doc, p), dict)]
        where = draw(st.sampled_from(holders))
        holder = _get(doc, where)
        if not isinstance(holder, dict):
            return draw(values)
        known = [k for k in holder if isinstance(k, str)]
        if known and draw(st.booleans()):
            key = _misspell(draw, draw(st.sampled_from(known)))
        else:
            key = draw(st.text(st.characters(codec="utf-8"), min_size=1, max_size=12))
        holder[key] = draw(values)
        return doc
    path = draw(st.sampled_from(paths))
    parent, last = _get(doc, path[:-1]), path[-1]
    if op == "delete":
        del parent[last]
    elif op == "replace":
        parent[last] = draw(values)
    elif op == "scale":
        value = parent[last]
        if isinstance(value, bool) or not isinstance(value, (int, float, list)):
            parent[last] = draw(values)
        else:
            factor = draw(st.sampled_from(FACTORS))
            if isinstance(value, list):
                parent[last] = [
                    x * factor if isinstance(x, (int, float)) and not isinstance(x, bool) else x
                    for x in value
                ]
            else:
                parent[last] = value * factor
    else:  # resize a list
        value = parent[last]
        if isinstance(value, list) and value:
            n = draw(st.sampled_from([0, 1, 2, len(value) - 1, len(value) + 1, 1000]))
            parent[last] = (value * (n // len(value) + 1))[:n]
        else:
            parent[last] = draw(st.lists(values, max_size=3))
    return doc


def _key_lines(text: str) -> list[int]:
    lines = text.splitlines()
    return [i for i, line in enumerate(lines) if re.match(r"^\s*-?\s*[A-Za-z_][\w]*\s*:", line)]


def mutate_text(draw, text: str) -> bytes:
    """A change of the text of a document; the bytes of the file."""
    lines = text.splitlines(keepends=True)
    keyed = _key_lines(text)
    op = draw(st.sampled_from(["duplicate", "tag", "bomb", "nest", "bytes", "control",
                               "truncate", "random", "huge", "scalar"]))  # fmt: skip
    if op == "duplicate" and keyed:
        i = draw(st.sampled_from(keyed))
        line = lines[i].replace("- ", "  ", 1) if lines[i].lstrip().startswith("- ") else lines[i]
        lines.insert(i + 1, line if line.endswith("\n") else line + "\n")
        return "".join(lines).encode()
    if op == "tag" and keyed:
        i = draw(st.sampled_from(keyed))
        key, _, rest = lines[i].partition(":")
        lines[i] = f"{key}: {draw(st.sampled_from(TAGS))} {rest.strip() or 'x'}\n"
        return "".join(lines).encode()
    if op == "bomb":
        levels, width = draw(st.integers(2, 12)), draw(st.integers(2, 12))
        bomb = [f"bomb0: &b0 [{', '.join(['lol'] * width)}]"]
        for k in range(1, levels):
            bomb.append(f"bomb{k}: &b{k} [{', '.join([f'*b{k - 1}'] * width)}]")
        return (text + "\n" + "\n".join(bomb) + "\n").encode()
    if op == "nest" and keyed:
        i = draw(st.sampled_from(keyed))
        depth = draw(st.sampled_from([10, 49, 50, 51, 100, 1000, 20000]))
        inner = "[" * depth + "]" * depth
        if draw(st.booleans()):
            inner = "{a: " * depth + "1" + "}" * depth
        key, _, _ = lines[i].partition(":")
        lines[i] = f"{key}: {inner}\n"
        return "".join(lines).encode()
    data = text.encode()
    if op == "bytes":
        at = draw(st.integers(0, len(data)))
        return data[:at] + draw(st.sampled_from(BAD_BYTES)) + data[at:]
    if op == "control":
        at = draw(st.integers(0, len(text)))
        changed = text[:at] + draw(st.sampled_from(CONTROL)) + text[at:]
        return changed.encode("utf-8", "surrogatepass")
    if op == "truncate":
        return data[: draw(st.integers(0, len(data)))]
    if op == "random":
        return draw(st.binary(max_size=300))
    if op == "huge":
        return data + b"#" + b"x" * (MAX_BYTES + 10 - len(data)) + b"\n"
    return draw(st.sampled_from([b"", b"42", b"- a\n- b\n", b"~", b"text", b"---\n...\n---\n"]))


def _dump(doc) -> str:
    return yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)


@st.composite
def document(draw, path: Path) -> bytes:
    """The bytes of a mutated copy of the bundled file ``path``."""
    text = path.read_text()
    doc = yaml.safe_load(text)
    n = draw(st.integers(0, 3))
    for _ in range(n):
        doc = mutate_tree(draw, doc)
    if n:
        text = _dump(doc)
    if n == 0 or draw(st.integers(0, 3)) == 0:
        return mutate_text(draw, text)
    return text.encode()


def _robot_file(draw, folder: Path, path: Path, name: str = "robot.yaml") -> Path:
    """A mutated copy of the bundled robot ``path`` in ``folder``, its URDF maybe not a URDF."""
    for urdf in URDFS:
        shutil.copy(urdf, folder / urdf.name)
    target = folder / name
    if draw(st.booleans()):
        doc = yaml.safe_load(path.read_text())
        choice = draw(st.sampled_from(["missing", "not_urdf", "truncated", "self", "folder",
                                       "package", "urdf"]))  # fmt: skip
        if choice == "missing":
            doc["urdf"] = {"file": "missing.urdf"}
        elif choice == "not_urdf":
            (folder / "bad.urdf").write_bytes(draw(st.one_of(st.sampled_from(NOT_URDF),
                                                             st.binary(max_size=100))))  # fmt: skip
            doc["urdf"] = {"file": "bad.urdf"}
        elif choice == "truncated":
            data = URDFS[0].read_bytes()
            (folder / "bad.urdf").write_bytes(data[: draw(st.integers(0, len(data)))])
            doc["urdf"] = {"file": "bad.urdf"}
        elif choice == "self":
            doc["urdf"] = {"file": name}
        elif choice == "folder":
            doc["urdf"] = {"file": "."}
        elif choice == "package":
            doc["urdf"] = {
                "package": draw(st.sampled_from(["example-robot-data", "no-such-package", "pip"])),
                "path": draw(st.sampled_from(["robots/none.urdf", "", "../../..", "x"])),
            }
        else:
            doc["urdf"] = draw(values)
        for _ in range(draw(st.integers(0, 1))):
            doc = mutate_tree(draw, doc)
        target.write_text(_dump(doc))
    else:
        target.write_bytes(draw(document(path)))
    return target


def _dotted(path) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def _validate(args: list[str]) -> tuple[int, str]:
    out, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings(), contextlib.redirect_stdout(out):
        warnings.simplefilter("ignore")
        with contextlib.redirect_stderr(err):
            code = main(["validate", *args])
    return code, err.getvalue()


def draw_case(draw, kind: str, folder: Path) -> tuple[list[str], bool]:
    """Write the files of one example into ``folder``.

    Returns:
        The arguments of ``wbc validate``, and whether every value of the files reaches the
        models (not when the scenario's own ``overrides`` may replace some of them).
    """
    path = draw(st.sampled_from(FILES[kind]))
    note(f"{kind} {path.name}")
    if kind == "robot":
        return [str(_robot_file(draw, folder, path))], True
    if kind == "stack":
        target = folder / "stack.yaml"
        target.write_bytes(draw(document(path)))
        scenario = SCENARIO_OF_STACK.get(path)
        if scenario is not None and draw(st.booleans()):
            return [str(target), "--scenario", scenario.stem], scenario not in OVERRIDING
        return [str(target)], True
    target = folder / "scenario.yaml"
    robot, stack = PARTS[path]
    part = draw(st.sampled_from(["file", "file", "robot", "stack", "set"]))
    exact = path not in OVERRIDING
    if part == "file":
        target.write_bytes(draw(document(path)))
        return [str(target)], exact
    doc = yaml.safe_load(path.read_text())
    args = [str(target)]
    if part == "robot":
        _robot_file(draw, folder, ROBOT_DIR / f"{robot}.yaml")
        doc["robot"] = "robot.yaml"
    elif part == "stack":
        (folder / "stack.yaml").write_bytes(draw(document(stack)))
        doc.setdefault("controller", {})["stack"] = "stack.yaml"
    else:
        paths = _key_paths(load_scenario(path).raw)
        for _ in range(draw(st.integers(1, 3))):
            where = draw(st.sampled_from(paths)) if draw(st.integers(0, 4)) else ("nowhere",)
            value = draw(values)
            text = yaml.safe_dump(value, default_flow_style=True, width=10**9).strip()
            text = text.removesuffix("\n...").removesuffix("...").strip()
            args += ["--set", f"{_dotted(where)}={text}"]
    target.write_text(_dump(doc))
    return args, exact


def _non_finite(node) -> bool:
    if isinstance(node, dict):
        return any(_non_finite(k) or _non_finite(v) for k, v in node.items())
    if isinstance(node, list):
        return any(_non_finite(v) for v in node)
    return isinstance(node, float) and not math.isfinite(node)


def _given_non_finite(args: list[str], folder: Path) -> bool:
    """Whether a file of the example or a ``--set`` value holds a NaN or an infinity."""
    texts = [p.read_bytes() for p in folder.glob("*.yaml")]
    sets = [a.split("=", 1)[1] for i, a in enumerate(args) if i and args[i - 1] == "--set"]
    places = [a.split("=", 1)[0] for i, a in enumerate(args) if i and args[i - 1] == "--set"]
    if len(set(places)) == len(places):  # a value set twice may be replaced by a finite one
        texts += [s.encode() for s in sets]
    for text in texts:
        try:
            if _non_finite(yaml.safe_load(text)):
                return True
        except (yaml.YAMLError, ValueError, RecursionError):
            pass
    return False


def check(code: int, err: str, folder: Path, args: list[str] = (), exact: bool = True) -> None:
    """Exit 0 or 2 with a few short lines on stderr; no NaN or infinity accepted."""
    assert code in (0, 2), f"exit {code}: {err}"
    if code == 0 and exact:
        assert not _given_non_finite(list(args), folder), "a NaN or an infinity was accepted"
    assert "Traceback" not in err, err
    shown = err
    for path in (str(folder), str(bundled_dir("robots").parent), str(Path.cwd())):
        shown = shown.replace(path, "")
    assert len(shown.splitlines()) <= MAX_LINES, err
    for line in shown.splitlines():
        assert len(line.strip()) <= MAX_CHARS, f"{len(line)} characters: {err}"
    if code == 2:
        assert err.startswith("error: "), err
    else:
        assert err == "", err


@pytest.fixture(scope="module")
def workdir():
    folder = Path(tempfile.mkdtemp(prefix="wbcfz"))
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.parametrize("kind", sorted(FILES))
@given(data=st.data())
def test_any_mutated_declaration_ends_in_a_short_message(workdir, kind, data):
    with tempfile.TemporaryDirectory(dir=workdir) as name:
        folder = Path(name)
        args, exact = draw_case(data.draw, kind, folder)
        code, err = _validate(args)
        note(f"wbc validate {' '.join(args)} -> {code}: {err}")
        check(code, err, folder, args, exact)
