"""What an aircraft observes of its neighbours: in id order, with its own noise stream."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from ripna_events.engines.sensing import noise_stream, observe
from ripna_events.laws.base import Observation
from ripna_events.model.params import Params

idents = st.lists(st.integers(0, 10_000), min_size=0, max_size=12, unique=True)


def _obs(ident: int) -> Observation:
    return Observation(ident, 0.5 * ident, -0.25 * ident, 0.001 * ident, 0.1, 0.0)


@given(idents, st.randoms(use_true_random=False))
def test_observations_come_in_id_order_whatever_order_they_are_given(ids, rnd) -> None:
    """The true states come back sorted by id, from any order, in order or not."""
    shuffled = [_obs(i) for i in ids]
    rnd.shuffle(shuffled)
    expected = tuple(_obs(i) for i in sorted(ids))
    assert observe(shuffled, Params(), None) == expected
    assert observe(list(expected), Params(), None) == expected


@given(idents, st.randoms(use_true_random=False))
def test_noise_is_drawn_in_id_order_whatever_order_they_are_given(ids, rnd) -> None:
    """With noise, a shuffled neighbour list gets the same draws as the sorted one."""
    params = Params(pos_noise=0.2, heading_noise_deg=0.5)
    shuffled = [_obs(i) for i in ids]
    rnd.shuffle(shuffled)
    in_order = [_obs(i) for i in sorted(ids)]
    got = observe(shuffled, params, noise_stream(3, 7))
    assert got == observe(in_order, params, noise_stream(3, 7))
    assert [o.ident for o in got] == sorted(ids)
