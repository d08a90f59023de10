# SPDX-License-Identifier: GPL-3.0-or-later
"""The bench package (bench/) is imported from the repository's root, wherever pytest runs."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
