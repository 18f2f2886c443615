"""The reference docs stay true: every label and relationship type of the projection is
documented and each example query runs on the bundled data; the stream format's
examples are read by the perception pipeline."""

from __future__ import annotations

import json
import re

import pytest

from app.config import PROJECT_ROOT
from graph.cypher.schema import NODE_TABLES, REL_TABLES
from learning.perception import read_csv, read_jsonl, segment

DOCS = PROJECT_ROOT / "docs"


def _blocks(name: str, language: str) -> list[str]:
    text = (DOCS / name).read_text()
    return [b.strip() for b in re.findall(rf"^```{language}\n(.*?)^```", text, re.M | re.S)]


def test_every_label_property_and_relationship_type_is_documented():
    text = (DOCS / "graph-schema.md").read_text()
    for label, columns in NODE_TABLES.items():
        row = next((line for line in text.splitlines() if line.startswith(f"| `{label}` |")),
                   None)
        assert row is not None, label
        for name, _ in columns:
            assert f"`{name}`" in row, (label, name)
    for kind in REL_TABLES:
        assert re.search(rf"^### .*`{kind}", text, re.M), kind


def test_each_example_query_answers_on_the_bundled_data(client):
    queries = _blocks("graph-schema.md", "cypher")
    assert len(queries) >= len(REL_TABLES) - 1     # TOOL and AFFECTED share one
    assert client.post("/hypotheses/generate", json={}).status_code == 200
    readme = (PROJECT_ROOT / "README.md").read_text()
    shown = [b.strip() for b in re.findall(r"^```cypher\n(.*?)^```", readme, re.M | re.S)]
    assert len(shown) >= 2
    for query in queries + shown:
        answer = client.post("/cypher", json={"query": query})
        assert answer.status_code == 200, (query, answer.text)
        assert set(answer.json()) >= {"columns", "rows"}


def test_the_stream_examples_are_read_and_segmented():
    [jsonl] = _blocks("streams.md", "jsonl")
    stream = read_jsonl(jsonl.splitlines())
    assert len(stream.samples) == 3 and stream.dimensions["Red Cube"] == (0.05, 0.05, 0.05)
    assert stream.has_gripper
    [csv] = _blocks("streams.md", "csv")
    tracked = read_csv(csv)
    assert len(tracked.samples) == 4 and tracked.samples[2].poses == {}
    segment(stream)   # too short to be an action, but a stream the pipeline reads


#: Every Markdown file a newcomer reads: the README, then the reference docs.
PAGES = ["README.md", *(f"docs/{p.name}" for p in sorted(DOCS.glob("*.md")))]


@pytest.mark.parametrize("name", PAGES)
def test_the_files_and_routes_the_docs_name_exist(name, client):
    text = (PROJECT_ROOT / name).read_text()
    for path in re.findall(r"`((?:learning|graph|app|sim|planner|data|tests|bench|examples|"
                           r"docs|docker|migrations|reports)/[\w/.-]*\w)`", text):
        if "*" in path or "<" in path or "NAME" in path:     # patterns and placeholders
            continue
        assert (PROJECT_ROOT / path).exists(), path
    templates = [re.compile(re.sub(r"\{[^}]+\}", "[^/]+", p) + "$")
                 for p in client.get("/openapi.json").json()["paths"]]
    for route in re.findall(r"`(?:GET|POST|PUT|PATCH|DELETE) (/[\w/{}.-]+)", text):
        route = route.rstrip(".")
        if route.startswith("/dashboard"):
            continue
        assert any(t.match(route) for t in templates), route


@pytest.mark.parametrize("name", PAGES)
def test_the_links_commands_and_make_targets_exist(name):
    from typer.main import get_command

    from app.cli import cli

    text = (PROJECT_ROOT / name).read_text()
    here = (PROJECT_ROOT / name).parent
    # Relative Markdown links and pictures point at files of the repository.
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"[a-z]+://", target) or target.startswith("#"):
            continue
        assert (here / target.split("#")[0]).exists(), (name, target)
    # Code: the lines of code blocks and the inline code spans.
    code = [line.split("#", 1)[0] for block in re.findall(r"^```[^\n]*\n(.*?)^```", text,
                                                          flags=re.M | re.S)
            for line in block.splitlines()]
    code += re.findall(r"`([^`\n]+)`", re.sub(r"^```.*?^```", "", text, flags=re.M | re.S))
    # `akg SUBCOMMAND` names a command of the console script, `akg keys X` one of keys.
    group = get_command(cli)
    keys = group.commands["keys"]
    for span in code:
        for sub in re.findall(r"(?:^|[\s/=])akg ([a-z][a-z-]+)", span):
            assert sub in group.commands, (name, span)
        for sub in re.findall(r"akg keys ([a-z]+)", span):
            assert sub in keys.commands, (name, span)
    # `make TARGET` names a target of the Makefile.
    targets = set(re.findall(r"^([a-z][\w-]*):", (PROJECT_ROOT / "Makefile").read_text(),
                             flags=re.M))
    for span in code:
        for target in re.findall(r"(?:^|[\s;&])make ([a-z][\w-]*)", span):
            assert target in targets, (name, span)
    # Scripts run as `python path.py` exist.
    for script in re.findall(r"python ([\w/.-]+\.py)", text):
        if "NAME" in script:
            continue
        assert (PROJECT_ROOT / script).is_file(), (name, script)


def _default_cells(section: str) -> dict[str, str]:
    """``AKG_NAME`` -> its default cell, from the table rows (a row may name two
    variables, ``A` / `B``, with two defaults, ``1` / `2``)."""
    out = {}
    for first, second in re.findall(r"^\| ([^|]*AKG_[^|]*) \| ([^|]*) \|", section, re.M):
        names = re.findall(r"`(AKG_[A-Z_]+)`", first)
        defaults = second.split(" / ") if len(names) > 1 else [second]
        assert len(defaults) == len(names), (first, second)
        out.update(zip(names, defaults))
    return out


def test_the_readme_configuration_table_has_every_setting_with_its_default():
    from pydantic_core import PydanticUndefined

    from app.config import Settings

    text = (PROJECT_ROOT / "README.md").read_text()
    section = text[text.index("## Configuration"):]
    section = section[:section.index("\n## ", 1)]
    cells = _default_cells(section)
    for field, info in Settings.model_fields.items():
        name = f"AKG_{field.upper()}"
        assert name in cells, name
        default = info.default
        if default is PydanticUndefined:
            default = info.default_factory()
        cell = cells[name]
        if isinstance(default, bool) or isinstance(default, (list, dict)):
            assert json.dumps(default) in cell or f"`{json.dumps(default)}`" in cell, (name, cell)
        elif isinstance(default, (int, float)):
            shown = re.search(r"`?(-?[\d.]+(?:e-?\d+)?)`?", cell)
            assert shown and float(shown[1]) == float(default), (name, cell, default)
        elif isinstance(default, str) and default:
            assert f"`{default}`" in cell, (name, cell, default)
        # paths and None are described in words (the repository's data/, beside the file)
    # Every variable the code reads from the environment is in a table too.
    read = set()
    for folder in ("app", "graph", "learning", "planner", "sim", "docker"):
        for path in (PROJECT_ROOT / folder).rglob("*"):
            if path.suffix in (".py", ".sh"):
                read |= set(re.findall(r"(AKG_[A-Z_]+)", path.read_text()))
    for name in sorted(read):
        if name.startswith("AKG_TEST_") or name == "AKG_":
            continue
        assert name in cells, name


def test_the_readme_layout_table_matches_the_code():
    import subprocess

    text = (PROJECT_ROOT / "README.md").read_text()
    section = text[text.index("## Layout"):]
    section = section[:section.index("\n## ", 1)]
    listed = set()
    for cell in re.findall(r"^\| ([^|]+) \|", section, flags=re.M):
        listed |= {p.rstrip("/") for p in re.findall(r"`([^`]+)`", cell)}
    for path in listed:
        assert (PROJECT_ROOT / path).exists(), path
    tracked = subprocess.run(["git", "ls-files"], cwd=PROJECT_ROOT, capture_output=True,
                             text=True, check=True).stdout.split()
    folders = {name.split("/")[0] for name in tracked if "/" in name
               and not name.startswith(".")}
    assert folders <= listed, sorted(folders - listed)
