import numpy as np
import pytest

from synthesis.actor.articulation import CONTROLS, viseme_curves
from synthesis.frontend.phones import normalise_phone, phone_class

FPS = 100.0
JAW, ROUND, SPREAD, CLOSURE, TUCK = range(5)


def curves(phones):
    """Phones as (name, duration) in seconds, laid end to end."""
    timed, t = [], 0.0
    for name, duration in phones:
        timed.append((name, t, t + duration))
        t += duration
    return viseme_curves(timed, int(round(t * FPS)), FPS), timed


def at(curve, timed, index):
    _, start, end = timed[index]
    return curve[int((start + end) / 2 * FPS)]


def test_names_are_normalised():
    assert normalise_phone("'oU") == "oU"
    assert normalise_phone(",aU") == "aU"
    assert normalise_phone("@2") == "@"
    assert normalise_phone("_:") == "pau"
    assert phone_class("'aI") == ("open", "front_close")


def test_bilabial_closes_the_lips_between_open_vowels():
    c, timed = curves([("a", 0.15), ("p", 0.08), ("a", 0.15)])
    assert at(c, timed, 1)[CLOSURE] > 0.85
    assert at(c, timed, 0)[CLOSURE] < 0.3
    assert at(c, timed, 0)[JAW] > 0.6


def test_labiodental_tucks_the_lower_lip():
    c, timed = curves([("i:", 0.15), ("f", 0.09), ("i:", 0.15)])
    assert at(c, timed, 1)[TUCK] > 0.8
    assert at(c, timed, 0)[TUCK] < 0.3


def test_vowels_differ_in_the_expected_direction():
    c, timed = curves([("_", 0.2), ("A:", 0.2), ("_", 0.2), ("u:", 0.2), ("_", 0.2), ("i:", 0.2), ("_", 0.2)])
    open_a, round_u, spread_i = at(c, timed, 1), at(c, timed, 3), at(c, timed, 5)
    assert open_a[JAW] > spread_i[JAW] + 0.4
    assert round_u[ROUND] > 0.8 > spread_i[ROUND]
    assert spread_i[SPREAD] > 0.5 > round_u[SPREAD]


def test_weak_phone_takes_its_shape_from_its_neighbours():
    """/h/ barely constrains the mouth: between /u:/ vowels it stays rounded (coarticulation)."""
    c, timed = curves([("u:", 0.15), ("h", 0.08), ("u:", 0.15)])
    assert at(c, timed, 1)[ROUND] > 0.7


def test_gain_scales_excursions_but_not_closure():
    timed = [("A:", 0.0, 0.2), ("m", 0.2, 0.3), ("A:", 0.3, 0.5)]
    plain = viseme_curves(timed, 50, FPS, gain=1.0)
    strong = viseme_curves(timed, 50, FPS, gain=1.3)
    np.testing.assert_allclose(strong[:, JAW], 1.3 * plain[:, JAW])
    np.testing.assert_allclose(strong[:, CLOSURE], plain[:, CLOSURE])


def test_curves_are_continuous():
    c, _ = curves([("b", 0.07), ("oU", 0.2), ("t", 0.06), ("_", 0.2)])
    assert c.shape == (53, len(CONTROLS))
    assert np.abs(np.diff(c, axis=0)).max() < 0.25


@pytest.mark.parametrize("name", ["Q", "zz", "'@@"])
def test_unknown_phones_fall_back_to_a_class(name):
    assert phone_class(name)
