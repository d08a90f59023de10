# SPDX-License-Identifier: GPL-3.0-or-later
"""`make bench`: speed against error (see bench/README.md)."""
