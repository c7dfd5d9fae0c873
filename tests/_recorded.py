"""Configurations the recorded answers of the ascent tests start from (one home for both files)."""

import numpy as np

#: The Panda start of the recorded self-motion and numeric-IK ascents.
PANDA_Q0 = np.array(
    [
        -2.1522871030335962,
        -0.0025459681811306201,
        0.58814238308430733,
        -2.9856755968674227,
        -2.0401275103074736,
        3.4818555565605931,
        -2.4892409294168911,
    ]
)
