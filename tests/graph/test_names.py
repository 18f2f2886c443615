"""Name keys: equal exactly for names that differ only in case or Unicode normalisation."""

from __future__ import annotations

import doctest
import unicodedata

import pytest
from hypothesis import given
from hypothesis import strategies as st

from graph import names
from graph.names import name_key, normal_name


def test_doctests():
    assert doctest.testmod(names).failed == 0


@pytest.mark.parametrize("one, other", [
    ("toy", "TOY"), ("Caf\u00e9", "Cafe\u0301"), ("CAF\u00c9", "cafe\u0301"),
    ("Stra\u00dfe", "STRASSE"), ("\u01f0", "J\u030c"), ("\u1e9e", "ss"),
])
def test_names_differing_in_case_or_normalisation_share_a_key(one, other):
    assert name_key(one) == name_key(other)


@pytest.mark.parametrize("one, other", [("toy", "toys"), ("cafe", "caf\u00e9"), ("a b", "ab")])
def test_other_names_have_other_keys(one, other):
    assert name_key(one) != name_key(other)


@given(st.text(max_size=40))
def test_the_key_is_nfc_a_fixed_point_and_blind_to_normalisation(text):
    key = name_key(text)
    assert unicodedata.is_normalized("NFC", key)
    assert name_key(key) == key
    assert name_key(unicodedata.normalize("NFD", text)) == key
    assert unicodedata.is_normalized("NFC", normal_name(text))
