"""Option values that start with a minus sign are values, not options."""

from rollerblader.cli.main import _join_negative_lists


def test_negative_number_lists_and_ranges_are_values():
    assert _join_negative_lists(["--initial-velocity", "-0.5,0.1,2"]) == \
        ["--initial-velocity=-0.5,0.1,2"]
    assert _join_negative_lists(["--range", "-0.6:0.6,-1:1"]) == ["--range=-0.6:0.6,-1:1"]
    # a real option after an option stays an option
    assert _join_negative_lists(["--out", "-", "--quiet"]) == ["--out", "-", "--quiet"]
    assert _join_negative_lists(["--cycles", "-q"]) == ["--cycles", "-q"]
