"""Reading YAML cannot crash or hang: any text or bytes give a value or a short ScenarioError."""

import random
import tracemalloc

import pytest
import yaml

from wbc.bundled import KINDS, bundled_dir
from wbc.cli.main import main
from wbc.core import safe_yaml
from wbc.core.errors import ScenarioError
from wbc.core.safe_yaml import (
    INT_LIMIT,
    MAX_BYTES,
    MAX_DEPTH,
    MAX_ITEMS,
    MAX_VALUES,
    PureLoader,
    parse_yaml,
    read_yaml_file,
)
from wbc.core.spec import load_yaml
from wbc.runs.scenario import apply_override
from wbc.studies.sweep import SweepError, parse_vary

LOADERS = sorted({safe_yaml.Loader, PureLoader}, key=lambda c: c.__name__)


@pytest.fixture(params=LOADERS, ids=lambda c: c.__name__)
def loader(request):
    return request.param


def refused(text, loader=None, match=""):
    """The ScenarioError of ``text``, checked to be short (speed is measured apart, not here)."""
    with pytest.raises(ScenarioError, match=match) as info:
        parse_yaml(text, "doc.yaml", loader)
    assert len(str(info.value)) < 300, str(info.value)
    assert str(info.value).startswith("doc.yaml: ")
    return info.value


def _bomb(levels=9, width=10):
    lines = [f"l0: &l0 [{', '.join(['lol'] * width)}]"]
    for i in range(1, levels):
        lines.append(f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * width)}]")
    return "\n".join(lines) + "\n"


# --- the bundled files -------------------------------------------------------------------------


def test_the_libyaml_loader_is_used_when_pyyaml_has_it():
    if yaml.__with_libyaml__:
        assert safe_yaml.Loader is safe_yaml.FastLoader
        assert issubclass(safe_yaml.Loader, yaml.CSafeLoader)


@pytest.mark.parametrize("kind", KINDS)
def test_bundled_files_load_to_the_same_data_as_safe_load(kind, loader):
    files = sorted(bundled_dir(kind).glob("*.yaml"))
    assert files
    for path in files:
        text = path.read_text(encoding="utf-8")
        assert parse_yaml(text, path, loader) == yaml.safe_load(text), path
        assert load_yaml(path) == yaml.safe_load(text), path


def test_ordinary_yaml_is_read_as_before(loader):
    text = (
        "a: 1\nb: [1.5, -2, 0x1f, 1_000, .inf, ~, yes, 'x', !!str 3, !!float 2]\n"
        "c: {d: null, e: 2021-01-02}\nbase: &base {x: 1, y: 2}\nf:\n  <<: *base\n  x: 3\n"
        "g: *base\nh: |\n  text\n"
    )
    assert parse_yaml(text, "doc.yaml", loader) == yaml.safe_load(text)
    assert parse_yaml("\ufeffa: 1\n", "doc.yaml", loader) == {"a": 1}
    assert parse_yaml("", "doc.yaml", loader) is None
    assert parse_yaml(f"a: {-INT_LIMIT}\nb: {INT_LIMIT - 1}\n", "doc.yaml", loader) == {
        "a": -INT_LIMIT,
        "b": INT_LIMIT - 1,
    }


# --- files -------------------------------------------------------------------------------------


def test_a_file_that_is_not_utf8_names_the_byte_offset(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: x\nowner: Jos\xe9\n".encode("latin-1"))
    with pytest.raises(ScenarioError, match=r"line 2: not UTF-8 text: byte 0xe9 at byte offset 18"):
        load_yaml(path)
    path.write_bytes(b"\xff\xfea\x00:\x00")  # UTF-16
    with pytest.raises(ScenarioError, match=r"not UTF-8 text: byte 0xff at byte offset 0"):
        load_yaml(path)


def test_a_file_larger_than_the_limit_is_not_read(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_bytes(b"a: 1\n" + b"#" * MAX_BYTES)
    with pytest.raises(ScenarioError, match=rf"file too large: {MAX_BYTES + 5} bytes"):
        load_yaml(path)
    with pytest.raises(ScenarioError, match=r"too long: more than"):
        parse_yaml("a" * (MAX_BYTES + 1))


def test_missing_file_and_non_mapping_documents(tmp_path):
    with pytest.raises(ScenarioError, match="file not found"):
        load_yaml(tmp_path / "nope.yaml")
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(ScenarioError, match="expected a mapping at the top level"):
        load_yaml(path)
    assert read_yaml_file(path) == [1, 2]


def test_random_bytes_never_escape_as_another_exception(tmp_path):
    rng = random.Random(0)
    path = tmp_path / "noise.yaml"
    for _ in range(300):
        path.write_bytes(bytes(rng.randrange(256) for _ in range(rng.randint(0, 300))))
        try:
            load_yaml(path)
        except ScenarioError as exc:
            assert len(str(exc)) < 300
    # and the CLI reports it as bad input
    path.write_bytes(b"a: \xff\n")
    assert main(["validate", str(path)]) == 2


# --- limits and rules --------------------------------------------------------------------------


def test_nesting_deeper_than_the_limit_names_the_line(loader):
    deep = MAX_DEPTH + 10
    block = "".join("  " * i + f"k{i}:\n" for i in range(deep)) + "  " * deep + "v\n"
    refused(block, loader, rf"^doc.yaml: line {MAX_DEPTH + 1}, column \d+: .*nested deeper than")
    refused("a: " + "[" * deep + "]" * deep, loader, "nested deeper than 50 levels")
    # nesting reached through an alias counts too
    alias = f"a: &a {'[' * 30}{']' * 30}\nb: {'[' * 25}*a{']' * 25}\n"
    refused(alias, loader, r"line 2, column \d+: lists and mappings nested deeper than 50")
    ok = "a: " + "[" * (MAX_DEPTH - 1) + "]" * (MAX_DEPTH - 1)
    assert parse_yaml(ok, "doc.yaml", loader)["a"]


def test_very_deep_flow_nesting_is_refused_quickly(loader):
    refused("a: " + "[" * 200_000, loader, "nest")


def test_an_alias_bomb_is_refused_without_being_expanded(loader):
    tracemalloc.start()
    try:
        error = refused(_bomb(), loader, r"alias \*l\d expands the document to more than")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20e6
    assert error.path.startswith("line ")
    # within the limit, aliases are fine
    assert parse_yaml(_bomb(levels=3), "doc.yaml", loader)["l2"][0][0][0] == "lol"


def test_many_aliases_to_a_large_value_count_at_their_expanded_size(loader):
    text = f"big: &b [{', '.join(['1'] * 1000)}]\nuses: [{', '.join(['*b'] * 200)}]\n"
    refused(text, loader, rf"alias \*b expands the document to more than {MAX_VALUES} values")
    merges = "b: &b {" + ", ".join(f"k{i}: 1" for i in range(2000)) + "}\n"
    merges += "".join(f"m{j}: {{<<: *b}}\n" for j in range(100))
    refused(merges, loader, "alias \\*b expands")


def test_a_recursive_alias_is_refused(loader):
    refused("a: &a [1, *a]\n", loader, r"line 1, column 11: the alias \*a is inside the value")
    refused("a: &a {b: {c: *a}}\n", loader, "recursive document")


def test_duplicate_keys_name_both_lines(loader):
    error = refused("a: 1\nb: 2\na: 3\n", loader, r"duplicate key 'a' \(first given on line 1\)")
    assert error.path == "line 3, column 1"
    refused("x:\n  k: 1\n  j: 2\n  k: 3\n", loader, r"line 4.*duplicate key 'k'.*line 2")
    refused("1: a\n1.0: b\n", loader, r"duplicate key '1.0' \(first given on line 1\)")
    refused("true: a\nyes: b\n", loader, "duplicate key 'yes'")
    refused("{a: 1, a: 2}", loader, "duplicate key 'a'")
    refused("? [a, b]\n: 1\n", loader, "a mapping key must be a plain value")


@pytest.mark.parametrize(
    ("value", "shown"),
    [
        ("!!binary aGVsbG8=", "!!binary"),
        ("!!python/object/apply:os.system ['echo hi']", "!!python/object/apply:os.system"),
        ("!!python/name:os.system", "!!python/name:os.system"),
        ("!custom x", "!custom"),
        ("!!set {a, b}", "!!set"),
        ("!!omap [a: 1]", "!!omap"),
        ("!!timestamp 2021-01-01", "!!timestamp"),
        ("!" + "x" * 5000 + " y", "!xxxx"),
    ],
)
def test_tags_other_than_the_core_ones_are_refused(value, shown, loader):
    refused(f"a: 1\nb: {value}\n", loader, rf"line 2, column 4: the tag {shown}.* is not allowed")


def test_a_list_longer_than_the_limit_is_refused(loader):
    refused("a: [" + "1," * MAX_ITEMS + "1]\n", loader, rf"a list of more than {MAX_ITEMS} elem")


def test_a_list_at_the_limit_is_read():
    assert len(parse_yaml("a: [" + "1," * (MAX_ITEMS - 1) + "1]\n")["a"]) == MAX_ITEMS


def test_a_document_with_too_many_values_is_refused(loader):
    text = "".join(f"k{i}: [1, 2, 3, 4, 5, 6, 7, 8, 9]\n" for i in range(MAX_VALUES // 10 + 1))
    refused(text, loader, rf"the document holds more than {MAX_VALUES} values")


@pytest.mark.parametrize(
    ("value", "cause"),
    [
        (str(INT_LIMIT), "is out of range"),
        (str(-INT_LIMIT - 1), "is out of range"),
        ("0x" + "f" * 17, "is out of range"),
        (":".join(["59"] * 20), "is out of range|too many digits"),
        ("9" * 5000, r"integer '9{30,}\.\.\. has too many digits"),
        ("!!int " + "1" * 200, "too many digits"),
    ],
)
def test_integers_beyond_the_range_are_refused(value, cause, loader):
    refused(f"a: {value}\n", loader, rf"line 1, column \d+: .*{cause}")


@pytest.mark.parametrize(
    ("text", "cause"),
    [
        ("a: 2021-13-45\n", "cannot read '2021-13-45'"),
        ("a: !!bool maybe\n", "cannot read 'maybe'"),
        ("a: !!int abc\n", "cannot read 'abc'"),
        ("a: !!map [1]\n", "expected a mapping node"),
        ("a: [unclosed\n", "invalid YAML: while parsing a flow sequence"),
        ("a: 1\n---\nb: 2\n", "expected a single document"),
        ("a: *nowhere\n", "found undefined alias 'nowhere'"),
        ("a: &x 1\nb: &x 2\n", "found duplicate anchor 'x'"),
        ("a:\n\t- b\n", "invalid YAML"),
        ("a: b\x00c\n", r"line 1, column 5: invalid YAML: the character #x0 is not allowed"),
        ("a: \ud800\n", "the character #xd800 is not allowed"),
    ],
)
def test_invalid_yaml_is_a_short_error_naming_the_line(text, cause, loader):
    error = refused(text, loader, cause)
    assert error.path.startswith("line ")


def test_token_soup_never_escapes_as_another_exception(loader):
    rng = random.Random(1)
    tokens = [
        *"ab:-[]{},'\"#?|>!&*\n\t ",
        "&x ",
        "*x",
        "!!int ",
        "!!binary ",
        "!tag ",
        "<<: ",
        "---\n",
        "%YAML 1.1\n",
        "2021-02-30",
        "9" * 40,
        "1e999",
        "\x00",
        "é",
    ]
    for _ in range(1500):
        text = "".join(rng.choice(tokens) for _ in range(rng.randint(1, 30)))
        try:
            parse_yaml(text, "doc.yaml", loader)
        except ScenarioError as exc:
            assert len(str(exc)) < 300


# --- values given on the command line ------------------------------------------------------------


@pytest.mark.parametrize(
    ("assignment", "cause"),
    [
        ("a=!!python/name:os.system", "the tag !!python/name:os.system is not allowed"),
        ("a=&x [*x]", "recursive document"),
        ("a={b: 1, b: 2}", "duplicate key 'b'"),
        ("a=" + "9" * 5000, "too many digits"),
        ("a=[unclosed", "invalid YAML"),
    ],
)
def test_override_values_are_read_by_the_same_rules(assignment, cause):
    with pytest.raises(ScenarioError, match=rf"^--set a=.*: invalid value .*{cause}") as info:
        apply_override({}, assignment)
    assert info.value.file == "<override>"  # a value no study can cure (wbc.studies.montecarlo)
    assert len(str(info.value)) < 300


def test_override_alias_bomb():
    with pytest.raises(ScenarioError, match="expands the document"):
        apply_override({}, "a=" + _bomb().replace("\n", ", ").replace("l0:", "{l0:")[:-2] + "}")


def test_sweep_values_are_read_by_the_same_rules():
    with pytest.raises(SweepError, match="is not valid YAML: the tag !!binary is not allowed"):
        parse_vary("seed=1,!!binary aGVsbG8=")
    assert parse_vary("seed=1,2").values == (1, 2)
