"""The Cypher guards on their own: write clauses in any case and spacing, CALL, bounded and
unbounded variable-length patterns, and text that only looks like a clause."""

from __future__ import annotations

import pytest
from hypothesis import given, strategies as st

from graph.cypher.guards import (
    MAX_DEPTH,
    MAX_GENERATED,
    MAX_HOPS,
    MAX_OPERATORS,
    BoundExceeded,
    WRITE_KEYWORDS,
    GuardError,
    check_query,
    is_explain,
    quote_reserved_types,
    strip_literals,
)
from graph.cypher.lexer import DASHES, LEFT_ARROWS, RIGHT_ARROWS


@given(keyword=st.sampled_from(sorted(WRITE_KEYWORDS)),
       cases=st.lists(st.booleans(), min_size=12, max_size=12),
       before=st.sampled_from([" ", "\n", "\t", "  \n ", "/* x */ "]),
       after=st.sampled_from([" ", "\n", "\t(", " n", "\r\n"]))
def test_every_write_keyword_is_refused_in_any_case_and_spacing(keyword, cases, before, after):
    spelled = "".join(c.upper() if up else c.lower() for c, up in zip(keyword, cases * 2))
    with pytest.raises(GuardError):
        check_query(f"MATCH (n){before}{spelled}{after}n")


@pytest.mark.parametrize("query", [
    "MATCH (n:Object) WHERE n.name = 'CREATE DELETE SET' RETURN n",
    'MATCH (n) WHERE n.name = "x; DETACH DELETE n" RETURN n',
    "MATCH (n) RETURN n.name AS `delete`",
    "MATCH (n) // DELETE n\nRETURN n",
    "MATCH (n) /* SET n.x = 1 */ RETURN n",
    "MATCH (n) WHERE n.set = 1 RETURN n",
    "MATCH (n) RETURN {create: 1, remove: 2}",
    "MATCH (n) WHERE n.id = $delete RETURN n",
    "CALL show_tables() RETURN *",
    "MATCH (a)-[*1..3]->(b) RETURN a",
    "MATCH (a)-[:IN*2]->(b) RETURN a",
    f"MATCH (a)-[r:HAS_VALUE*1..{MAX_HOPS}]->(b) RETURN a",
    "MATCH (a)-[* SHORTEST 1..4]->(b) RETURN a",
    "RETURN [1, 2, 3][0], 2 * 3",
    "MATCH (n) RETURN count(*)",
])
def test_reads_pass(query):
    check_query(query)


@pytest.mark.parametrize("query", [
    "MATCH (a)-[*]->(b) RETURN a", "MATCH (a)-[r*]-(b) RETURN a",
    "MATCH (a)-[:IN*2..]->(b) RETURN a", "MATCH (a)<-[* SHORTEST]-(b) RETURN a",
    f"MATCH (a)-[*1..{MAX_HOPS + 1}]->(b) RETURN a", "MATCH (a)-[*100]->(b) RETURN a",
    "CALL threads=1", "CALL read_csv('x') RETURN *", "call  SHOW_WARNINGS() RETURN *",
])
def test_unbounded_patterns_and_calls_are_refused(query):
    with pytest.raises(GuardError) as caught:
        check_query(query)
    assert caught.value.position is not None


def test_literals_are_blanked_in_place():
    query = "MATCH (n {name: 'a\\'DELETE'}) RETURN `x y`"
    stripped = strip_literals(query)
    assert len(stripped) == len(query) and "DELETE" not in stripped
    assert strip_literals("RETURN 'unterminated DELETE").strip() == "RETURN"


def test_the_in_relationship_type_works_as_written():
    assert quote_reserved_types("MATCH (o)-[:IN]->(e) WHERE o.x IN [1] RETURN 'IN'") == \
        "MATCH (o)-[:`IN`]->(e) WHERE o.x IN [1] RETURN 'IN'"
    assert quote_reserved_types("MATCH (a)-[r:TOOL|IN]->(b) RETURN r") == \
        "MATCH (a)-[r:TOOL|`IN`]->(b) RETURN r"
    assert is_explain("  explain MATCH (n) RETURN n") == "EXPLAIN"
    assert is_explain("MATCH (n) RETURN 'EXPLAIN'") is None



@pytest.mark.parametrize("query, refused", [
    ("RETURN range(1, 10)", False), ("RETURN RANGE( -5 , 5 )", False),
    ("RETURN range(10, 1, -1)", False), (f"UNWIND range(1, {MAX_GENERATED}) AS i RETURN i", False),
    (f"UNWIND range(0, {MAX_GENERATED}) AS i RETURN i", True),
    ("UNWIND range(1, 1000000000) AS i RETURN count(i)", True),
    ("RETURN range(1, 10000000, 2)", True), ("RETURN range(1, $n)", True),
    ("RETURN range(5)", True), ("RETURN range(1, 2, 3, 4)", True), ("RETURN range(1", True),
    ("RETURN range(1, size([1, 2]))", True), ("RETURN repeat('x', 5)", False),
    ("RETURN repeat('x', 2000000000)", True), ("RETURN lpad('x', $n, 'y')", True),
    ("RETURN rpad('x', 10, 'y')", False), ("MATCH (n) WHERE n.range = 1 RETURN n", False),
    ("RETURN 'range(1, 1000000000)'", False),
])
def test_values_the_engine_builds_in_one_step_are_bounded(query, refused):
    """range/repeat/lpad/rpad make their value before the engine's timeout can act."""
    if refused:
        with pytest.raises(GuardError) as caught:
            check_query(query)
        assert caught.value.position is not None
    else:
        check_query(query)


@pytest.mark.parametrize("query", [
    "CALL `threads`=1", "CALL `home_directory`='/etc'", "CALL `timeout`=100000000",
    "CALL `READ_CSV_SERIAL`('/x.csv') RETURN *", "CALL `read_parquet`('/x') RETURN *",
    "CALL `show_attached_databases`() RETURN *", "CALL `storage_info`('Object') RETURN *",
    "CALL current_setting('home_directory') RETURN *", "CALL `db`.`labels`() RETURN *",
    "CALL /* c */ `threads` = 1", "call\u3000threads=1",
])
def test_calls_are_refused_however_the_name_is_quoted(query):
    with pytest.raises(GuardError) as caught:
        check_query(query)
    assert "CALL" in caught.value.detail and caught.value.position is not None


@pytest.mark.parametrize("dash", sorted(DASHES))
def test_every_dash_the_grammar_reads_is_a_dash_to_the_hop_bound(dash):
    with pytest.raises(GuardError):
        check_query(f"MATCH (a){dash}[*]{dash}>(b) RETURN count(*)")
    with pytest.raises(GuardError):
        check_query(f"MATCH (a){dash}[*1..25]{dash}(b) RETURN count(*)")
    checked = check_query(f"MATCH (a){dash}[*1..3]{dash}>(b) RETURN count(*)")
    assert checked.text == "MATCH (a)-[*1..3]->(b) RETURN count(*)"


@pytest.mark.parametrize("head", sorted(LEFT_ARROWS | RIGHT_ARROWS))
def test_every_arrow_head_is_an_arrow_head(head):
    left = head in LEFT_ARROWS
    query = f"MATCH (a){head}-[*]-(b) RETURN a" if left else f"MATCH (a)-[*]-{head}(b) RETURN a"
    with pytest.raises(GuardError):
        check_query(query)
    bounded = check_query(query.replace("[*]", "[*1..2]"))
    assert ("<-[*1..2]-(" if left else "-[*1..2]->") in bounded.text


def test_spaces_the_grammar_reads_separate_keywords_and_are_ascii_for_the_engine():
    with pytest.raises(GuardError):
        check_query("MATCH\u3000(n)\u00a0DETACH\u2003DELETE\u205fn")
    assert check_query("MATCH\u3000(n)\u00a0RETURN\u2003n").text == "MATCH (n) RETURN n"
    assert check_query("RETURN '\u2010\u3000'").text == "RETURN '\u2010\u3000'"


@pytest.mark.parametrize("query", [
    "RETURN size(`range`(1, 2000000))", "RETURN `RANGE`(0, 1000000)",
    "RETURN `repeat`('x', 2000000000)", "RETURN `lpad`('x', $n, 'y')",
])
def test_quoted_generators_are_bounded_as_plain_ones(query):
    with pytest.raises(GuardError):
        check_query(query)


@pytest.mark.parametrize("query", [
    "MATCH (o:Object) RETURN o.name AS set", "WITH 1 AS load RETURN load",
    "MATCH (n) RETURN n.delete", "WITH 1 AS set RETURN set + 1, set",
    "MATCH (set:Object) RETURN set.name", "UNWIND [1] AS remove RETURN remove ORDER BY remove",
    "RETURN {load: 1, copy: 2} AS m", "MATCH (n) WHERE n.name = 'x' RETURN n.create AS c",
])
def test_keywords_used_as_names_are_reads(query):
    check_query(query)


@pytest.mark.parametrize("query", [
    "WITH 1 AS load LOAD FROM '/etc/passwd' RETURN *",
    "WITH 1 AS copy COPY (MATCH (n) RETURN n) TO '/tmp/x.csv'",
    "WITH 1 AS checkpoint CHECKPOINT", "WITH 1 AS set MATCH (n) SET n.x = set",
    "MATCH (n) WITH n AS delete DELETE delete", "WITH 1 AS create CREATE (:Object)",
])
def test_a_clause_after_a_variable_of_its_name_is_still_a_clause(query):
    with pytest.raises(GuardError):
        check_query(query)


def test_nesting_and_operators_are_bounded_before_the_engine():
    check_query("RETURN " + "(" * MAX_DEPTH + "1" + ")" * MAX_DEPTH)
    for deep in ("RETURN " + "(" * (MAX_DEPTH + 1) + "1" + ")" * (MAX_DEPTH + 1),
                 "RETURN " + "[" * 1000 + "]" * 1000,
                 "RETURN " + "CASE WHEN true THEN " * 40 + "1" + " END" * 40):
        with pytest.raises(BoundExceeded) as caught:
            check_query(deep)
        assert caught.value.bound == "depth" and str(MAX_DEPTH) in caught.value.detail
    check_query("RETURN " + "+".join(["1"] * (MAX_OPERATORS + 1)))
    check_query("RETURN [" + ", ".join(["1 + 1"] * 2000) + "]")   # many short expressions
    for long in ("RETURN " + "+".join(["1"] * (MAX_OPERATORS + 2)),
                 "RETURN " + "NOT " * 3000 + "true",
                 "MATCH (n) WHERE " + " OR ".join(["n.id = 1"] * 300) + " RETURN n"):
        with pytest.raises(BoundExceeded) as caught:
            check_query(long)
        assert caught.value.bound == "operators"


#: Inputs that made the regex guard quadratic, and others of the kind, as (name, a
#: function of a size): each built at 10 kB and 20 kB.
ADVERSARIAL = {
    "escaped quotes in a string": lambda n: "RETURN '" + "\\'" * (n // 2) + "'",
    "comment openers": lambda n: "RETURN 1 " + "/* */" * (n // 5),
    "words": lambda n: "RETURN " + " ".join(["a"] * (n // 2)),
    "strings": lambda n: "RETURN [" + ",".join(["'x'"] * (n // 4)) + "]",
    "quoted names": lambda n: "RETURN " + " ".join(["`a``b`"] * (n // 7)),
    "brackets": lambda n: "RETURN " + "[[[1]]]," * (n // 8) + "1",
    "dashes": lambda n: "MATCH " + ", ".join(["(a)-[]-(b)"] * (n // 12)) + " RETURN 1",
    "spaces": lambda n: "RETURN 1" + " " * n + "AS x",
    "unicode dashes": lambda n: "MATCH " + ", ".join(["(a)\u2010[]\u2010>(b)"] * (n // 13))
    + " RETURN 1",
    "generators": lambda n: "RETURN " + ",".join(["range(1, 2)"] * (n // 12)),
}


@pytest.mark.parametrize("name", sorted(ADVERSARIAL))
def test_the_guard_is_linear_in_the_query(name):
    """The work (characters read and tokens visited, counted by the guard) is a bounded
    multiple of the length, and doubles when the length does."""
    work = {}
    for size in (10_000, 20_000):
        query = ADVERSARIAL[name](size)
        try:
            work[size] = check_query(query).work / len(query)
        except GuardError:
            pytest.fail(f"{name} should pass the guard")
    assert work[20_000] <= 10 and work[20_000] <= work[10_000] * 1.05 + 0.1, work


@given(st.lists(st.sampled_from(list("()[]{}-<>*.:;'\"`$/\\ \nabcMATCHRETURN19,=")
                                + ["\u2010", "\u27e9", "\u3000", "CALL", "SET", "range(",
                                   "/*", "*/", "//", " AS ", "LOAD"]),
                max_size=200).map("".join))
def test_any_text_is_refused_or_passed_in_linear_work(text):
    try:
        checked = check_query(text)
    except GuardError as error:
        assert error.position is None or 0 <= error.position <= len(text)
        return
    assert checked.work <= 10 * len(text) + 10
    assert len(checked.text) == len(text)


def test_a_shortest_path_without_an_upper_bound_gets_the_hop_bound():
    check_query("MATCH p = shortestPath((a)-[*]-(b)) RETURN p")
    check_query("MATCH p = allShortestPaths((a)-[:IN*]->(b)) RETURN p")
    for query in ("MATCH p = shortestPath((a)-[*1..11]-(b)) RETURN p",
                  "MATCH p = shortestPath((a)-[*]-(b)), (c)-[*]-(d) RETURN p"):
        with pytest.raises(GuardError):
            check_query(query)
