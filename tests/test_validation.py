"""The shared parameter checks: each names the field and the value, and lets good values through."""

from types import SimpleNamespace

import numpy as np
import pytest

from warp_csph import validation


def _obj(**kw):
    return SimpleNamespace(**kw)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), "1.0", None, True])
def test_finite_refuses_non_numbers_and_non_finite(value):
    with pytest.raises(ValueError, match=rf"^scn\.a must be finite, got {value!r}$"):
        validation.finite("scn", _obj(a=value), "a")


def test_finite_accepts_numpy_and_python_numbers():
    validation.finite("scn", _obj(a=-3, b=np.float32(2.5), c=np.float64(-1e300)), "a", "b", "c")


@pytest.mark.parametrize("value", [0.0, -1e-30, float("nan"), float("inf")])
def test_positive_refuses(value):
    with pytest.raises(ValueError, match=r"scn\.b must be finite and > 0, got "):
        validation.positive("scn", _obj(a=1.0, b=value), "a", "b")


def test_non_negative_allows_zero_and_the_sentinel_only():
    validation.non_negative("scn", _obj(a=0.0, b=-1.0), "a", "b", default=-1.0)
    with pytest.raises(ValueError, match=r"scn\.b must be finite and >= 0 \(or -1: derived\), got -2\.0"):
        validation.non_negative("scn", _obj(b=-2.0), "b", default=-1.0, why="or -1: derived")
    with pytest.raises(ValueError, match=r"scn\.b must be finite and >= 0, got -1\.0"):
        validation.non_negative("scn", _obj(b=-1.0), "b")


@pytest.mark.parametrize("closed, lo_ok, hi_ok", [("[]", True, True), ("()", False, False), ("[)", True, False),
                                                  ("(]", False, True)])
def test_interval_ends(closed, lo_ok, hi_ok):
    for value, ok in ((0.0, lo_ok), (1.0, hi_ok), (0.5, True), (1.5, False), (float("nan"), False)):
        o = _obj(x=value)
        if ok:
            validation.interval("scn", o, "x", 0.0, 1.0, closed)
        else:
            with pytest.raises(ValueError, match=rf"scn\.x must be in \{closed[0]}0, 1\{closed[1]}, got {value!r}"):
                validation.interval("scn", o, "x", 0.0, 1.0, closed)


def test_count_wants_an_integer_at_least_the_minimum():
    validation.count("scn", _obj(n=4), "n", 4)
    validation.count("scn", _obj(n=np.int64(9)), "n", 4)
    for bad in (3, 4.0, True, -7):
        with pytest.raises(ValueError, match=rf"scn\.n must be an integer >= 4 \(why\), got {bad!r}"):
            validation.count("scn", _obj(n=bad), "n", 4, "why")


def test_choice_lists_the_choices():
    validation.choice("scn", _obj(mode="a"), "mode", ("a", "b"))
    with pytest.raises(ValueError, match=r"scn\.mode must be one of \('a', 'b'\), got 'c'"):
        validation.choice("scn", _obj(mode="c"), "mode", {"a": 1, "b": 2})


def test_an_empty_prefix_gives_the_bare_field_name():
    with pytest.raises(ValueError, match=r"^cfl must be finite and > 0, got -1$"):
        validation.positive("", _obj(cfl=-1), "cfl")


def test_real_converts_and_names_the_field():
    assert validation.real("t", np.float32(0.5)) == 0.5 and validation.real("t", "2") == 2.0
    with pytest.raises(ValueError, match=r"^t must be a real number, got 'soon'$"):
        validation.real("t", "soon")
    with pytest.raises(ValueError, match=r"^left\.p must be finite, got nan$"):
        validation.real("left.p", float("nan"))
