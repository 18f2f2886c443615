"""The Cypher guards on their own: write clauses in any case and spacing, CALL, bounded and
unbounded variable-length patterns, and text that only looks like a clause."""

from __future__ import annotations

import pytest
from hypothesis import given, strategies as st

from graph.cypher.guards import (
    MAX_GENERATED,
    MAX_HOPS,
    WRITE_KEYWORDS,
    GuardError,
    check_query,
    is_explain,
    quote_reserved_types,
    strip_literals,
)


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
