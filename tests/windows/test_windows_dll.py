# SPDX-License-Identifier: GPL-3.0-or-later
"""The shipped Windows DLL needs nothing beyond Windows itself and exports only the C ABI.

Reads the PE headers with mingw's objdump. `make test-windows` builds the DLL first and sets
SIGHTLINE_REQUIRE_WINDOWS=1, so there a missing DLL or objdump fails instead of skipping.
"""
import os
import re
import shutil
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DLL = os.environ.get("SIGHTLINE_WINDOWS_DLL", os.path.join(ROOT, "build", "windows", "sightline_kd.dll"))
HEADER = os.path.join(ROOT, "native", "include", "sightline_kd.h")
OBJDUMP = "x86_64-w64-mingw32-objdump"

# DLLs that every Windows 10/11 x64 installation has. The mingw runtime DLLs
# (libwinpthread-1, libstdc++-6, libgcc_s_seh-1) are exactly what must not appear.
WINDOWS_DLLS = {"kernel32.dll", "msvcrt.dll", "ntdll.dll", "user32.dll", "advapi32.dll",
                "ws2_32.dll", "bcrypt.dll", "ucrtbase.dll"}


def _objdump():
    required = os.environ.get("SIGHTLINE_REQUIRE_WINDOWS") == "1"
    missing = [what for what, ok in ((DLL, os.path.exists(DLL)), (OBJDUMP, shutil.which(OBJDUMP))) if not ok]
    if missing:
        message = f"not available: {', '.join(missing)} (run `make windows-dll`)"
        if required:
            pytest.fail(message)
        pytest.skip(message)
    return subprocess.run([OBJDUMP, "-p", DLL], check=True, capture_output=True, text=True).stdout


def _imports(dump):
    return re.findall(r"^\s*DLL Name:\s*(\S+)", dump, flags=re.MULTILINE)


def _exports(dump):
    # The name pointer table: lines like "\t[   0] sl_abi_version" after its heading.
    table = dump.split("[Ordinal/Name Pointer] Table", 1)
    if len(table) < 2:
        return []
    names = []
    for line in table[1].splitlines()[1:]:
        match = re.match(r"^\s*\[\s*\d+\]\s+(\S+)\s*$", line)
        if not match:
            break
        names.append(match.group(1))
    return names


def _header_functions():
    with open(HEADER) as f:
        text = f.read()
    return set(re.findall(r"^SL_API\b[^(;]*?\b(sl_\w+)\s*\(", text, flags=re.MULTILINE))


def test_dll_is_x64():
    assert "file format pei-x86-64" in _objdump()


def test_dll_depends_only_on_windows_dlls():
    imports = _imports(_objdump())
    assert imports, "objdump found no import table at all"
    foreign = [name for name in imports
               if name.lower() not in WINDOWS_DLLS and not name.lower().startswith("api-ms-win-")]
    assert not foreign, f"the DLL needs DLLs that Windows does not ship: {foreign} (all imports: {imports})"


def test_dll_exports_exactly_the_c_abi():
    exports = _exports(_objdump())
    functions = _header_functions()
    assert len(functions) >= 9, f"header parse found only {sorted(functions)}"
    stray = sorted(name for name in exports if not name.startswith("sl_"))
    assert not stray, f"the DLL exports symbols outside the C ABI: {stray[:20]}"
    assert set(exports) == functions, (f"missing: {sorted(functions - set(exports))}, "
                                       f"extra: {sorted(set(exports) - functions)}")
