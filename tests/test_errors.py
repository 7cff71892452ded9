"""``UserError`` carries its parts as data; the one line a user sees is rendered from them."""

from __future__ import annotations

import pickle

import pytest

from ablate.errors import UserError
from ablate.spec.loading import with_file


@pytest.mark.parametrize(
    ("file", "field", "line"),
    [
        (None, None, "must be 1 or more: got 0"),
        ("s.yaml", None, "s.yaml: must be 1 or more: got 0"),
        (None, "seeds", "seeds: must be 1 or more: got 0"),
        ("s.yaml", "seeds", "s.yaml: seeds: must be 1 or more: got 0"),
    ],
)
def test_the_line_is_file_field_message_without_the_missing_parts(
    file: str | None, field: str | None, line: str
) -> None:
    err = UserError("must be 1 or more: got 0", file=file, field=field)
    assert str(err) == line
    assert (err.message, err.file, err.field) == ("must be 1 or more: got 0", file, field)


def test_the_parts_survive_a_process_boundary() -> None:
    err = pickle.loads(pickle.dumps(UserError("is odd: 3", file="a.yaml", field="x.y")))
    assert isinstance(err, UserError)
    assert (str(err), err.message, err.file, err.field) == (
        "a.yaml: x.y: is odd: 3",
        "is odd: 3",
        "a.yaml",
        "x.y",
    )


def test_with_file_names_the_file_and_keeps_a_message_with_colons() -> None:
    # resolution knows the field, not the file; the message itself may hold ": "
    err = with_file(UserError("x.y: looks like a field", field="x.y"), "run.yaml")
    assert (err.message, err.file, err.field) == ("x.y: looks like a field", "run.yaml", "x.y")
    assert str(err) == "run.yaml: x.y: x.y: looks like a field"
    named = UserError("m", file="other.yaml")
    assert with_file(named, "run.yaml") is named
