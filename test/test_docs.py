"""
The documentation holds: the README stays a front door, links resolve, parameter tables are true.

The parameter tables of ``docs/ros.md`` are checked against the nodes' declarations (the
``ParameterSpec`` tuples): every declared parameter has one row with its type, default, the
range rclpy enforces and whether it is read-only, and no row names an undeclared parameter.
The markdown parsing is plain text work, tested here without ROS; only the comparison with the
declarations imports the ROS modules (marker ``ros``).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path
import re
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / 'README.md'
DOCS = ROOT / 'docs'
ROS_DOC = DOCS / 'ros.md'

#: The README is a front door: at most this many lines (issue 17).
README_MAX_LINES = 250


def parameter_declarations() -> dict[str, tuple[Any, ...]]:
    """
    Return the declared parameters of each node, by node name: tuples of ``ParameterSpec``.

    The one place that knows where the declarations live; a move of the modules is fixed here.
    """
    from trajga_ros.ros.fake_arm.fake_arm_parameters import FAKE_ARM_PARAMETERS
    from trajga_ros.ros.support.parameters import PLANNER_PARAMETERS
    return {'trajga_planner': PLANNER_PARAMETERS, 'fake_arm': FAKE_ARM_PARAMETERS}


# --- markdown parsing (ROS-free) -------------------------------------------------------------

#: Columns of a parameter table after the first (whose header is the node's name in backticks).
PARAMETER_COLUMNS = ('type', 'default', 'range', 'set')

#: Words of the ``set`` column: a read-only parameter is set at start-up only.
READ_ONLY_WORDS = {'start-up': True, 'any time': False}

#: The largest int64, as the ``range`` column writes it.
INT64_MAX_WORD = 'int64 max'


@dataclass(frozen=True)
class ParameterRow:
    """
    One row of a parameter table, as written (the backticks removed).

    :ivar name: the parameter's name.
    :ivar type_name: ``bool``, ``int``, ``double``, ``string`` or an array of one (``double[]``).
    :ivar default: the default as written, e.g. ``[1.0, 1.0]``, ``''``, ``pi``.
    :ivar value_range: the range rclpy enforces, ``low..high``, or ``-`` for none.
    :ivar read_only: True when the ``set`` column says ``start-up``.
    """

    name: str
    type_name: str
    default: str
    value_range: str
    read_only: bool


def _cells(line: str) -> list[str]:
    """Split one markdown table line into its stripped cells (``|`` inside backticks kept)."""
    body = line.strip()
    if not (body.startswith('|') and body.endswith('|')):
        raise ValueError(f'not a table line: {line!r}')
    cells, current, in_code = [], '', False
    for char in body[1:-1]:
        if char == '`':
            in_code = not in_code
        if char == '|' and not in_code:
            cells.append(current.strip())
            current = ''
        else:
            current += char
    cells.append(current.strip())
    return cells


def _unquote(cell: str) -> str:
    """Return a cell without the backticks around it (``-`` and plain words unchanged)."""
    if len(cell) >= 2 and cell.startswith('`') and cell.endswith('`'):
        return cell[1:-1]
    return cell


def parameter_tables(markdown: str) -> dict[str, list[ParameterRow]]:
    """
    Find the parameter tables of a markdown text, by node name.

    A parameter table's header is ``| `<node>` | type | default | range | set | ... |``; each row
    names one parameter in backticks. Tables of other shapes are ignored.

    :param markdown: the text of a markdown file.
    :return: the rows of each node's table, in order.
    :raises ValueError: for a malformed row (a cell missing, two names in one row, an unknown
        ``set`` word) or a node with two tables.
    """
    lines = markdown.splitlines()
    tables: dict[str, list[ParameterRow]] = {}
    index = 0
    while index < len(lines):
        line = lines[index]
        index += 1
        if not line.lstrip().startswith('|'):
            continue
        header = _cells(line)
        node = re.fullmatch(r'`([A-Za-z_][A-Za-z0-9_]*)`', header[0])
        if node is None or tuple(header[1:5]) != PARAMETER_COLUMNS:
            continue
        if node.group(1) in tables:
            raise ValueError(f'two parameter tables of {node.group(1)}')
        index += 1  # the |---| line
        rows = tables.setdefault(node.group(1), [])
        while index < len(lines) and lines[index].lstrip().startswith('|'):
            cells = _cells(lines[index])
            index += 1
            if len(cells) < len(header):
                raise ValueError(f'row with {len(cells)} cells, not {len(header)}: {cells}')
            name = _unquote(cells[0])
            if not re.fullmatch(r'[A-Za-z_][A-Za-z0-9_]*', name):
                raise ValueError(f'a row names one parameter, in backticks: {cells[0]!r}')
            if cells[4] not in READ_ONLY_WORDS:
                raise ValueError(f'{name}: set must be one of {sorted(READ_ONLY_WORDS)}, '
                                 f'got {cells[4]!r}')
            rows.append(ParameterRow(name, cells[1], _unquote(cells[2]), _unquote(cells[3]),
                                     READ_ONLY_WORDS[cells[4]]))
    return tables


def _number(text: str, type_name: str) -> float | int:
    """Read one number of a default or range (``type_name`` int, double or range, any number)."""
    text = text.strip()
    if text == 'pi':
        return math.pi
    if text == INT64_MAX_WORD:
        return 2 ** 63 - 1
    if type_name == 'int':
        return int(text)
    if type_name == 'range':
        return float(text)
    if '.' not in text and text not in ('inf', '-inf'):
        # Parameter files are YAML and ROS parameters are typed: 1 is an int, not a double.
        raise ValueError(f'a double is written with a decimal point, got {text!r}')
    return float(text)


def parse_default(text: str, type_name: str) -> Any:
    """
    Read a default as the table writes it, for a parameter of ``type_name``.

    :param text: ``true``, ``2``, ``0.5``, ``pi``, ``base_link``, ``''``, ``[1.0, 1.0]``, ...
    :param type_name: the row's type (``double[]`` etc.).
    :return: the value (a list for an array type).
    :raises ValueError: when the text is not a value of that type.
    """
    if type_name.endswith('[]'):
        if not (text.startswith('[') and text.endswith(']')):
            raise ValueError(f'an array default is written [a, b], got {text!r}')
        inner = text[1:-1].strip()
        items = [item.strip() for item in inner.split(',')] if inner else []
        return [parse_default(item, type_name[:-2]) for item in items]
    if type_name == 'bool':
        if text not in ('true', 'false'):
            raise ValueError(f'a bool is true or false, got {text!r}')
        return text == 'true'
    if type_name in ('int', 'double'):
        return _number(text, type_name)
    if type_name == 'string':
        return '' if text == "''" else text
    raise ValueError(f'unknown type {type_name!r}')


def parse_range(text: str, type_name: str) -> tuple[float, float] | None:
    """
    Read a range cell: ``low..high`` (``int64 max`` allowed), or ``-`` for none.

    :raises ValueError: for any other text.
    """
    if text == '-':
        return None
    parts = text.split('..')
    if len(parts) != 2:
        raise ValueError(f'a range is low..high or -, got {text!r}')
    number_type = 'int' if type_name == 'int' else 'range'
    low, high = (_number(part, number_type) for part in parts)
    return float(low), float(high)


def type_name_of(value: Any) -> str:
    """Return the table's type word of a declared default (rclpy's parameter types)."""
    if isinstance(value, (list, tuple)):
        kinds = {type_name_of(item) for item in value}
        if len(kinds) != 1:
            raise ValueError(f'an array default needs items of one type, got {value!r}')
        return f'{kinds.pop()}[]'
    if isinstance(value, bool):
        return 'bool'
    if isinstance(value, int):
        return 'int'
    if isinstance(value, float):
        return 'double'
    if isinstance(value, str):
        return 'string'
    raise ValueError(f'no parameter type for {value!r}')


def same_value(written: Any, declared: Any) -> bool:
    """Compare a parsed default with a declared one (doubles to 1e-12 relative: ``pi``)."""
    if isinstance(declared, (list, tuple)):
        return (isinstance(written, list) and len(written) == len(declared)
                and all(same_value(a, b) for a, b in zip(written, declared)))
    if isinstance(declared, float):
        return isinstance(written, float) and math.isclose(written, declared, rel_tol=1e-12)
    return type(written) is type(declared) and written == declared


def table_mismatches(rows: list[ParameterRow], specs: tuple[Any, ...]) -> list[str]:
    """
    List every disagreement between a node's table and its declarations (empty: none).

    :param rows: the table's rows (:func:`parameter_tables`).
    :param specs: the declarations (objects with ``name``, ``default``, ``read_only``,
        ``floating_point_range`` and ``integer_range``).
    :return: one sentence per disagreement.
    """
    problems = []
    by_name: dict[str, ParameterRow] = {}
    for row in rows:
        if row.name in by_name:
            problems.append(f'{row.name}: two rows')
        by_name[row.name] = row
    declared = {spec.name: spec for spec in specs}
    problems += [f'{name}: in the table but not declared' for name in by_name
                 if name not in declared]
    for name, spec in declared.items():
        row = by_name.get(name)
        if row is None:
            problems.append(f'{name}: declared but not in the table')
            continue
        # An empty array's type is not in its default: such a spec names it (type_name).
        type_name = getattr(spec, 'type_name', None) or type_name_of(spec.default)
        if row.type_name != type_name:
            problems.append(f'{name}: type {row.type_name!r} in the table, {type_name!r} '
                            f'declared')
            continue
        try:
            written = parse_default(row.default, type_name)
            written_range = parse_range(row.value_range, type_name)
        except ValueError as exc:
            problems.append(f'{name}: {exc}')
            continue
        if not same_value(written, spec.default):
            problems.append(f'{name}: default {row.default!r} in the table, {spec.default!r} '
                            f'declared')
        declared_range = spec.floating_point_range or spec.integer_range
        if declared_range is not None:
            declared_range = (float(declared_range[0]), float(declared_range[1]))
        if written_range != declared_range:
            problems.append(f'{name}: range {row.value_range!r} in the table, '
                            f'{declared_range!r} declared')
        if row.read_only != spec.read_only:
            problems.append(f'{name}: read-only {row.read_only} in the table, '
                            f'{spec.read_only} declared')
    return problems


#: A markdown link or image: ``[text](target)`` or ``![alt](target "title")``.
LINK = re.compile(r'!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+"[^"]*")?\s*\)')
#: An HTML image or link: ``src="..."`` or ``href="..."``.
HTML_LINK = re.compile(r'(?:src|href)\s*=\s*"([^"]+)"')


def link_targets(markdown: str) -> list[str]:
    """
    Return the targets of the links and images of a markdown text, in order.

    Fenced code blocks and inline code are skipped (``[a, b](x)`` there is not a link).
    """
    text = re.sub(r'^( {0,3})(```|~~~).*?^\1\2[^\n]*$', '', markdown, flags=re.M | re.S)
    text = re.sub(r'`[^`\n]*`', '', text)
    return LINK.findall(text) + HTML_LINK.findall(text)


def heading_anchors(markdown: str) -> set[str]:
    """
    Return the anchors GitHub gives the headings of a markdown text.

    A heading's anchor is its text in lower case, without any character but letters, digits,
    spaces, ``-`` and ``_``, spaces turned into ``-``; a repeated one gets ``-1``, ``-2``, ...
    Headings inside fenced code blocks do not count.
    """
    text = re.sub(r'^( {0,3})(```|~~~).*?^\1\2[^\n]*$', '', markdown, flags=re.M | re.S)
    anchors: set[str] = set()
    for match in re.finditer(r'^#{1,6}[ \t]+(.+?)[ \t#]*$', text, flags=re.M):
        slug = re.sub(r'[^\w\- ]', '', match.group(1).strip().lower()).replace(' ', '-')
        anchor, repeat = slug, 0
        while anchor in anchors:
            repeat += 1
            anchor = f'{slug}-{repeat}'
        anchors.add(anchor)
    return anchors


def broken_links(path: Path) -> list[str]:
    """
    Return the relative link targets of a markdown file that name no existing file or heading.

    Targets with a scheme (``https:``, ``mailto:``) are not checked. A ``#fragment`` of a link
    to a markdown file (or of a bare ``#fragment``: this file) must be one of its headings'
    anchors (:func:`heading_anchors`).
    """
    broken = []
    for target in link_targets(path.read_text(encoding='utf-8')):
        if re.match(r'[A-Za-z][A-Za-z0-9+.-]*:', target):
            continue
        file_part, _, fragment = target.partition('#')
        linked = (path.parent / file_part) if file_part else path
        if not linked.exists():
            broken.append(target)
        elif fragment and linked.suffix == '.md' and fragment not in heading_anchors(
                linked.read_text(encoding='utf-8')):
            broken.append(target)
    return broken


def markdown_files() -> list[Path]:
    """Return README.md and every markdown file under docs/."""
    return [README, *sorted(DOCS.rglob('*.md'))]


# --- the parsing, ROS-free --------------------------------------------------------------------

TABLE = """
Some text | with a bar.

| `node_a` | type | default | range | set | meaning |
|---|---|---|---|---|---|
| `names` | string[] | `[j1, j2]` | - | start-up | the joints |
| `gain` | double | `0.5` | `0.0..1.0` | any time | a | b, in `x|y` |
| `seed` | int | `-1` | `-1..int64 max` | any time | -1: fresh |

| other | type | default | range | set |
|---|---|---|---|---|
| `ignored` | int | `1` | - | any time |
"""


@dataclass(frozen=True)
class FakeSpec:
    name: str
    default: Any
    floating_point_range: tuple[float, float] | None = None
    integer_range: tuple[int, int] | None = None
    read_only: bool = False


FAKE_SPECS = (FakeSpec('names', ['j1', 'j2'], read_only=True),
              FakeSpec('gain', 0.5, floating_point_range=(0.0, 1.0)),
              FakeSpec('seed', -1, integer_range=(-1, 2 ** 63 - 1)))


def test_parameter_tables_reads_only_tables_headed_by_a_node_name():
    tables = parameter_tables(TABLE)
    assert list(tables) == ['node_a']
    assert tables['node_a'] == [
        ParameterRow('names', 'string[]', '[j1, j2]', '-', True),
        ParameterRow('gain', 'double', '0.5', '0.0..1.0', False),
        ParameterRow('seed', 'int', '-1', '-1..int64 max', False)]


def test_a_table_that_matches_its_declarations_has_no_mismatch():
    assert table_mismatches(parameter_tables(TABLE)['node_a'], FAKE_SPECS) == []


@pytest.mark.parametrize(('row', 'problem'), [
    ('| `gain` | double | `0.25` | `0.0..1.0` | any time | m |', "gain: default '0.25'"),
    ('| `gain` | int | `0` | `0..1` | any time | m |', "gain: type 'int'"),
    ('| `gain` | double | `1` | `0.0..1.0` | any time | m |', 'gain: a double is written'),
    ('| `gain` | double | `0.5` | `0.0..2.0` | any time | m |', "gain: range '0.0..2.0'"),
    ('| `gain` | double | `0.5` | - | any time | m |', "gain: range '-'"),
    ('| `gain` | double | `0.5` | `0.0..1.0` | start-up | m |', 'gain: read-only True'),
])
def test_each_kind_of_disagreement_is_named(row, problem):
    text = TABLE.replace('| `gain` | double | `0.5` | `0.0..1.0` | any time | a | b, in `x|y` |',
                         row)
    problems = table_mismatches(parameter_tables(text)['node_a'], FAKE_SPECS)
    assert len(problems) == 1 and problems[0].startswith(problem), problems


def test_missing_extra_and_repeated_rows_are_named():
    rows = parameter_tables(TABLE)['node_a']
    assert table_mismatches(rows[:2], FAKE_SPECS) == ['seed: declared but not in the table']
    extra = [*rows, ParameterRow('speed', 'double', '1.0', '-', False)]
    assert table_mismatches(extra, FAKE_SPECS) == ['speed: in the table but not declared']
    assert table_mismatches([*rows, rows[0]], FAKE_SPECS) == ['names: two rows']


@pytest.mark.parametrize('row', [
    '| `a`, `b` | int | `0` | - | any time |',      # two parameters in one row
    '| `a` | int | `0` | - | sometimes |',          # unknown set word
    '| `a` | int | `0` |',                            # cells missing
])
def test_a_malformed_row_is_refused(row):
    text = '| `n` | type | default | range | set |\n|---|---|---|---|---|\n' + row + '\n'
    with pytest.raises(ValueError):
        parameter_tables(text)


@pytest.mark.parametrize(('text', 'type_name', 'value'), [
    ('[joint1, joint2]', 'string[]', ['joint1', 'joint2']),
    ('[pi, pi]', 'double[]', [math.pi, math.pi]),
    ("''", 'string', ''),
    ('false', 'bool', False),
    ('-1', 'int', -1),
    ('-1.0', 'double', -1.0),
    ('[]', 'double[]', []),
])
def test_parse_default_reads_each_type(text, type_name, value):
    assert parse_default(text, type_name) == value
    assert type(parse_default(text, type_name)) is type(value)


@pytest.mark.parametrize(('text', 'type_name'), [
    ('1', 'double'), ('yes', 'bool'), ('1.5', 'int'), ('joint1', 'string[]'), ('x', 'float'),
])
def test_parse_default_refuses_a_value_of_another_type(text, type_name):
    with pytest.raises(ValueError):
        parse_default(text, type_name)


def test_type_names_follow_rclpy_parameter_types():
    assert [type_name_of(v) for v in (True, 2, 0.5, 'a', ['a'], [1.0], [1])] == [
        'bool', 'int', 'double', 'string', 'string[]', 'double[]', 'int[]']


def test_link_targets_skip_code_and_find_images_and_html():
    text = ('See [ros](docs/ros.md#qos) and ![fig](docs/figures/a.png "A").\n'
            'In code `[a, b](x)` is no link.\n```\n[c](inside.md)\n```\n'
            '<img src="b.png"> [web](https://example.org)\n')
    assert link_targets(text) == ['docs/ros.md#qos', 'docs/figures/a.png', 'https://example.org',
                                  'b.png']


def test_broken_links_names_missing_files_and_headings(tmp_path):
    (tmp_path / 'there.md').write_text('# Top\n\n## The `x` part (y/z)\n', encoding='utf-8')
    page = tmp_path / 'page.md'
    page.write_text('## Here\n[a](there.md) [b](there.md#the-x-part-yz) [c](gone.md) '
                    '[d](#here) [e](mailto:x@example.org) [f](there.md#nowhere) [g](#gone)\n',
                    encoding='utf-8')
    assert broken_links(page) == ['gone.md', 'there.md#nowhere', '#gone']


def test_heading_anchors_follow_github():
    text = ("# The paper's cases: `trajga bench`\n## Outcomes (`a/msg/B`)\n## Tests\n## Tests\n"
            '```\n# not a heading\n```\n')
    assert heading_anchors(text) == {'the-papers-cases-trajga-bench', 'outcomes-amsgb',
                                     'tests', 'tests-1'}


# --- the repository's documents (ROS-free) ------------------------------------------------------

def test_the_readme_is_a_front_door_of_at_most_250_lines():
    lines = README.read_text(encoding='utf-8').splitlines()
    assert len(lines) <= README_MAX_LINES, f'README.md has {len(lines)} lines'


@pytest.mark.parametrize('path', markdown_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_names_an_existing_file(path):
    assert broken_links(path) == []


def test_the_readme_links_every_docs_page():
    linked = {(README.parent / target.split('#', 1)[0]).resolve()
              for target in link_targets(README.read_text(encoding='utf-8'))}
    pages = sorted(DOCS.glob('*.md'))
    assert pages
    assert [page.name for page in pages if page.resolve() not in linked] == []


def test_no_module_cites_a_file_outside_the_repository():
    citing = [str(path.relative_to(ROOT)) for path in sorted((ROOT / 'trajga_ros').rglob('*'))
              if path.is_file() and path.suffix in ('.py', '.md', '.txt', '.yaml')
              and 'INTERFACES.md' in path.read_text(encoding='utf-8')]
    assert citing == []


def test_the_ros_doc_has_a_parameter_table_per_node():
    tables = parameter_tables(ROS_DOC.read_text(encoding='utf-8'))
    assert sorted(tables) == ['fake_arm', 'trajga_planner']


# --- the parameter tables against the declarations (ROS) --------------------------------------

@pytest.mark.ros
@pytest.mark.parametrize('node', ['trajga_planner', 'fake_arm'])
def test_the_parameter_table_matches_the_declarations(node):
    tables = parameter_tables(ROS_DOC.read_text(encoding='utf-8'))
    assert table_mismatches(tables[node], parameter_declarations()[node]) == []
