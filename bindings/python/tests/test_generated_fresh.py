"""_cdef.py is what the header produces today (no hand-kept declarations),
and every function it declares is exported by the loaded library."""
import os
import re
import subprocess
import sys

GEN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "gen", "make_cdef.py")


def test_cdef_is_fresh():
    done = subprocess.run([sys.executable, GEN, "--check"], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_every_declared_function_resolves():
    import skewmag
    from skewmag import lib
    from skewmag._cdef import CDEF

    names = sorted(set(re.findall(r"\b(skewmag_\w+)\s*\((?!\s*\*)", CDEF)))
    assert "skewmag_fusion_update" in names and "skewmag_get_api" in names
    missing = [n for n in names if not hasattr(lib, n)]
    assert not missing, "declared in the header but not exported: %s" % missing
    assert skewmag.version() // 10000 == skewmag.VERSION_MAJOR
    assert skewmag.version_string() == skewmag.VERSION_STRING
