import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdi_plan.exceptions import InputError
from cdi_plan.io.json_strict import loads


@pytest.mark.parametrize(
    ("text", "line", "column", "message"),
    [
        ('{"a": 1, "a": 2}', 1, 10, "the key 'a' appears twice in one object"),
        ('{\n  "a": {"b": 1},\n  "c": [{"x": 1,\n "x": 2}]\n}', 4, 2, "the key 'x' appears"),
        ('{"a": {"k": 1}, "b": {"k": 1}, "a": 3}', 1, 32, "the key 'a' appears"),
        ("[1, 2,\n NaN]", 2, 2, "NaN is not a number cdi accepts"),
        ('{"x": -Infinity}', 1, 7, "-Infinity is not a number cdi accepts"),
        ('{"x": "NaN", "y": Infinity}', 1, 19, "Infinity is not a number"),
        ('{"x": [1e400]}', 1, 8, "1e400 is out of range"),
        ('{"x": -1' + "0" * 400 + "}", 1, 7, "-10000000000...000000 is out of range"),
        ('{"a\\"b": 1, "a\\"b": 2}', 1, 13, "the key 'a\"b' appears twice"),
    ],
)
def test_what_json_lets_pass_is_refused_where_it_is(
    text: str, line: int, column: int, message: str
) -> None:
    with pytest.raises(InputError) as info:
        loads(text)
    e = info.value
    assert (e.line, e.column) == (line, column) and e.message.startswith(message), e


def test_syntax_errors_and_deep_nesting_are_input_errors() -> None:
    with pytest.raises(InputError) as info:
        loads('{"a": 1,\n "b" 2}')
    assert (info.value.line, info.value.column) == (2, 6)
    with pytest.raises(InputError, match="nested too deeply"):
        loads("[" * 100_000 + "]" * 100_000)


def test_keys_equal_in_different_objects_or_as_values_are_fine() -> None:
    text = '{"a": "a", "b": {"a": 1}, "c": [{"a": 2}, {"a": 3}], "d": "NaN 1e400"}'
    assert loads(text) == json.loads(text)


values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=5),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=3), inner),
    max_leaves=20,
)


@settings(max_examples=150, deadline=None)
@given(values, st.integers(0, 4))
def test_valid_json_reads_as_python_reads_it(value: object, indent: int) -> None:
    text = json.dumps(value, indent=indent or None)
    assert loads(text) == json.loads(text)


@settings(max_examples=100, deadline=None)
@given(st.dictionaries(st.text(max_size=4), st.integers(), min_size=1, max_size=5), st.data())
def test_a_repeated_key_is_found_at_its_second_occurrence(
    value: dict[str, int], data: st.DataObject
) -> None:
    key = data.draw(st.sampled_from(sorted(value)))
    text = json.dumps(value)[:-1] + ", " + json.dumps(key) + ": 0}"
    with pytest.raises(InputError) as info:
        loads(text)
    assert info.value.column == len(json.dumps(value)[:-1]) + 3
