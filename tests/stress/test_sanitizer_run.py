# SPDX-License-Identifier: GPL-3.0-or-later
"""Under `make check-native`, the tests really run against the ASan+UBSan library."""
import os

import pytest

import sightline_kd as sk
from stress_scenes import SANITIZED


@pytest.mark.skipif(not SANITIZED, reason="only meaningful under make check-native")
def test_the_sanitized_library_is_the_one_loaded():
    sk.version()  # loads the library
    assert sk.library_path() == os.environ["SIGHTLINE_KD_LIBRARY"]
    with open("/proc/self/maps") as f:
        maps = f.read()
    assert os.environ["SIGHTLINE_KD_LIBRARY"] in maps
    assert "libasan" in maps
