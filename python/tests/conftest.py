import math

import numpy as np
import pytest

import swayless


def pytest_report_header(config):
    return f"swayless {swayless.__version__} from {swayless.__file__}"


# Paper, section II-B (simulation).
PAPER_WN = 2 * math.pi
PAPER_ZETA = 0.1
PAPER_K = 0.25
PAPER_VMAX = 240.0
PAPER_XF = 600.0
PAPER_WINDOW = (0.35, 0.45)


@pytest.fixture
def step_response():
    """Sampled response (t, x) of the paper's plant to the step K*v_max at 100 Hz for 0.5 s."""
    t = np.arange(0, 51) / 100.0
    plant = swayless.LinearModePlant(PAPER_WN, PAPER_ZETA)
    traj = plant.follow(swayless.Profile([1e6], [PAPER_K * PAPER_VMAX]), t)
    return t, traj.payload
