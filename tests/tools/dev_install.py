# SPDX-License-Identifier: GPL-3.0-or-later
"""Install a source folder into the running venv as a .pth entry (a development install).

Used by `make setup` for native/python, so `import sightline_kd` works in the venv and
picks up a rebuilt library without reinstalling.
"""
import os
import sys
import sysconfig

folder = os.path.abspath(sys.argv[1])
site = sysconfig.get_paths()["purelib"]
with open(os.path.join(site, "sightline_dev.pth"), "w") as f:
    f.write(folder + "\n")
print(f"sightline_kd: {folder} -> {site}")
