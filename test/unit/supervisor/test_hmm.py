"""HMM forward filter: hand-computed cases and invariants."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from online_behavior_selection.supervisor.hmm import HmmFilter, transition_matrix


def test_transition_matrix_matches_paper():
    A = transition_matrix(5, 0.95)
    assert np.allclose(np.diag(A), 0.95)
    assert np.allclose(A[0, 1], 0.05 / 4)
    assert np.allclose(A.sum(axis=0), 1.0)


def test_one_step_hand_computed():
    # K = 2, A = [[0.9, 0.2], [0.1, 0.8]], bel = (0.5, 0.5)
    # predict: (0.9*0.5 + 0.2*0.5, 0.1*0.5 + 0.8*0.5) = (0.55, 0.45)
    # update with likelihoods (0.2, 0.6): (0.11, 0.27) / 0.38
    A = np.array([[0.9, 0.2], [0.1, 0.8]])
    f = HmmFilter(A)
    f.predict()
    assert np.allclose(f.belief, [0.55, 0.45])
    f.update(np.log([0.2, 0.6]))
    assert np.allclose(f.belief, [0.11 / 0.38, 0.27 / 0.38])


def test_two_modalities_multiply():
    A = transition_matrix(3, 0.95)
    a, b = HmmFilter(A), HmmFilter(A)
    ft, vis = np.log([0.2, 0.3, 0.5]), np.log([0.6, 0.3, 0.1])
    a.step(ft, vis)
    b.step(ft + vis)
    assert np.allclose(a.belief, b.belief)


def test_all_minus_inf_modality_is_ignored():
    f = HmmFilter(transition_matrix(3, 0.95))
    f.step(np.log([0.7, 0.2, 0.1]))
    before = f.belief
    f.update(np.full(3, -np.inf))
    assert np.allclose(f.belief, before)
    assert f.update(np.full(3, np.nan)) is False


def test_minus_inf_for_some_states_keeps_belief_finite_and_recoverable():
    f = HmmFilter(transition_matrix(3, 0.95))
    for _ in range(50):
        f.step([0.0, -np.inf, -np.inf])
    assert f.belief[0] > 0.999
    # evidence for state 2 only must bring it back: the floor keeps it alive
    for _ in range(5):
        f.step([-np.inf, -np.inf, 0.0])
    assert np.argmax(f.belief) == 2


def test_extreme_evidence_does_not_produce_nan():
    f = HmmFilter(transition_matrix(4, 0.95))
    f.step([1e308, -1e308, 0.0, np.inf])
    assert np.all(np.isfinite(f.belief))
    assert np.isclose(f.belief.sum(), 1.0)


def test_rejects_bad_matrix():
    with pytest.raises(ValueError, match="columns must sum to 1"):
        HmmFilter(np.array([[0.5, 0.5], [0.4, 0.6]]))


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.lists(
            st.one_of(
                st.floats(allow_nan=True, allow_infinity=True),
                st.floats(-1e6, 1e6),
            ),
            min_size=4,
            max_size=4,
        ),
        min_size=1,
        max_size=20,
    )
)
def test_belief_is_always_a_distribution(sequence):
    f = HmmFilter(transition_matrix(4, 0.95))
    for ll in sequence:
        bel = f.step(ll)
        assert np.all(np.isfinite(bel))
        assert np.all(bel >= 0)
        assert np.isclose(bel.sum(), 1.0)
