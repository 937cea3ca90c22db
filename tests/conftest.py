import numpy as np
import pytest

from shaketable import paper
from shaketable.signals import paper_signal


def assert_phase_close(actual, desired, atol):
    """Phases agree modulo 2 pi."""
    diff = np.angle(np.exp(1j * (np.asarray(actual) - np.asarray(desired))))
    np.testing.assert_allclose(diff, 0.0, rtol=0, atol=atol)


@pytest.fixture
def paper_record():
    t, a = paper_signal()
    return t, a, paper.TABLE2_FS, paper.TABLE2_F0
