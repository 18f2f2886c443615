"""Neo4j's spellings in Ladybug's terms, on the text alone (tests/app/test_cypher_api.py
runs them on the engine): renamed functions, 0-based positions, literals left alone,
and the answer's columns named as Neo4j names them."""

from __future__ import annotations

import pytest
from hypothesis import given, settings, strategies as st

from graph.cypher.dialect import column_names, translate
from graph.cypher.guards import GuardError


@pytest.mark.parametrize("neo4j, ladybug", [
    ("RETURN type(r)", "RETURN label(r)"),
    ("RETURN TYPE (r)", "RETURN label (r)"),
    ("RETURN toString(1), toInteger('2'), toFloat('3'), toBoolean('true')",
     "RETURN to_string(1), to_int64('2'), to_double('3'), to_bool('true')"),
    ("RETURN split('a,b', ',')", "RETURN string_split('a,b', ',')"),
    ("RETURN labels(n)", "RETURN [label(n)]"),
    ("RETURN tail(l)", "RETURN list_slice(l, 2, -1)"),
    ("RETURN head(l)", "RETURN (CASE WHEN size(l) = 0 THEN NULL ELSE list_extract(l, 1) END)"),
    ("RETURN last(collect(x))",
     "RETURN (CASE WHEN size(collect(x)) = 0 THEN NULL ELSE list_extract(collect(x), -1) "
     "END)"),
    # Positions: 0-based, a slice's end exclusive; negative ones from the end.
    ("RETURN l[0], l[2], l[-1]", "RETURN l[1], l[3], l[-1]"),
    ("RETURN l[1..], l[..-1], l[1..3], l[-2..]", "RETURN l[2..], l[..-2], l[2..3], l[-2..]"),
    ("RETURN l[i]", "RETURN l[CASE WHEN (i) < 0 THEN (i) ELSE (i) + 1 END]"),
    ("RETURN l[..n]", "RETURN l[..CASE WHEN (n) < 0 THEN (n) - 1 ELSE (n) END]"),
    ("RETURN collect(x)[0], $p[0], n.tags[0], `my list`[0]",
     "RETURN collect(x)[1], $p[1], n.tags[1], `my list`[1]"),
    ("RETURN labels(n)[0]", "RETURN [label(n)][1]"),
    ("RETURN l[l[0]]", "RETURN l[CASE WHEN (l[1]) < 0 THEN (l[1]) ELSE (l[1]) + 1 END]"),
    ("RETURN head(labels(n))",
     "RETURN (CASE WHEN size([label(n)]) = 0 THEN NULL ELSE list_extract([label(n)], 1) "
     "END)"),
    ("RETURN substring(s, 1, 3)", "RETURN substring(s, (1) + 1, 3)"),
    ("RETURN substring(s, toInteger(x)), substring(s, head(l), 2)",
     "RETURN substring(s, (to_int64(x)) + 1, size(s)), substring(s, ((CASE WHEN size(l) = 0 "
     "THEN NULL ELSE list_extract(l, 1) END)) + 1, 2)"),
    ("RETURN l[toInteger(x)], head(l[1..])[0]",
     "RETURN l[CASE WHEN (to_int64(x)) < 0 THEN (to_int64(x)) ELSE (to_int64(x)) + 1 END], "
     "(CASE WHEN size(l[2..]) = 0 THEN NULL ELSE list_extract(l[2..], 1) END)[1]"),
    ("RETURN substring(toString(x), 2)",
     "RETURN substring(to_string(x), (2) + 1, size(to_string(x)))"),
])
def test_neo4j_spellings_become_ladybugs(neo4j, ladybug):
    assert translate(neo4j) == ladybug


@pytest.mark.parametrize("query", [
    "MATCH (a)-[r:HAS_VALUE]->(v) RETURN a",           # a pattern's brackets
    "MATCH (a)-[*1..3]->(b) RETURN b",                  # a variable-length pattern
    "MATCH (a)<-[:IN]-(b) RETURN [1, 2][..0] AS x",     # an end of 0 is 0 in both
    "RETURN [1, 2] AS l, x IN [1] AS y",                # lists after keywords
    "UNWIND [1, 2] AS x WITH [x] AS l RETURN l",
    "RETURN 'type(r) and l[0]' AS s, \"labels(n)\" AS t",   # strings
    "RETURN 1 // type(r) l[0]\n",                       # comments
    "RETURN n.type(x)",                                 # a property, not a function
    "RETURN m['key']",                                  # a key, not a position
    "RETURN to_string(1), label(r), list_extract(l, 1)",  # Ladybug's own names
])
def test_what_is_no_neo4j_spelling_is_left_alone(query):
    assert translate(query) == query


def test_a_slice_literal_after_a_list_is_still_translated():
    assert translate("RETURN [1, 2, 3][1..]") == "RETURN [1, 2, 3][2..]"


@pytest.mark.parametrize("query, engine, expected", [
    ("MATCH (o) RETURN o.name, count(*)", ["o.name", "COUNT_STAR()"], ["o.name", "count(*)"]),
    ("MATCH (o) RETURN count(o) AS n, collect(o.name)[..2] ORDER BY n DESC LIMIT 3",
     ["n", "LIST_SLICE(COLLECT(o.name),CAST(1, INT64),2)"], ["n", "collect(o.name)[..2]"]),
    ("MATCH (o) RETURN DISTINCT  toUpper( o.name )  // shout\n", ["UPPER(o.name)"],
     ["toUpper( o.name )"]),
    ("MATCH (o) RETURN o.name AS `the name`, o.id", ["the name", "o.id"], ["the name", "o.id"]),
    ("MATCH (o) WITH o, count(*) AS c RETURN o.name, c", ["o.name", "c"], ["o.name", "c"]),
    ("MATCH (o) RETURN o.name AS name UNION MATCH (a) RETURN a.name", ["name"], ["name"]),
    ("MATCH (o) RETURN {a: o.id, b: [1, 2]}, 'x, y'", ["STRUCT_PACK(...)", "x, y"],
     ["{a: o.id, b: [1, 2]}", "'x, y'"]),
    ("CALL { MATCH (o) RETURN o } RETURN count(o)", ["COUNT(o._ID)"], ["count(o)"]),
    ("MATCH (o) RETURN *", ["o"], ["o"]),                  # the engine's names
    ("MATCH (o) RETURN o.a, o.b", ["only one"], ["only one"]),   # cannot be matched
    ("CALL show_tables() RETURN *", ["id", "name"], ["id", "name"]),
])
def test_columns_are_named_as_neo4j_names_them(query, engine, expected):
    assert column_names(query, engine) == expected


_PIECES = st.sampled_from(list("()[]{}.,'\"`$-:;/* \nabl0123")) | st.sampled_from(
    ["type(", "labels(", "head(", "last(", "tail(", "substring(", "RETURN ", " AS ", "..",
     "UNION ", "ORDER BY ", "WITH ", "//", "/*", "*/"])


@settings(max_examples=500, deadline=None)
@given(st.lists(_PIECES, max_size=40).map("".join))
def test_any_text_translates_and_names_columns_without_failing(query):
    """Whatever is sent, the rewrite answers (the engine then says what is wrong), and text
    with no function call and no bracket is left as it is."""
    translated = translate(query)
    assert column_names(query, ["a"]) is not None
    if not any(c in query for c in "(["):
        assert translated == query


@pytest.mark.parametrize("query", [
    "RETURN " + "head(" * 6 + "l" + ")" * 6,          # each level repeats its list
    "RETURN " + "l[" * 6 + "i" + "]" * 6,             # each level repeats its position
    "RETURN " + ", ".join(["head(head(head(head(" + "x" * 40 + "))))"] * 100),
])
def test_rewrites_that_would_grow_without_bound_are_refused(query):
    with pytest.raises(GuardError):
        translate(query)


def test_four_levels_translate():
    assert "list_extract" in translate("RETURN " + "head(" * 4 + "l" + ")" * 4)
