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


def test_constants_equal_what_the_c_compiler_computes(tmp_path):
    """The generator evaluates macro expressions in Python; check every
    integer and float against the C compiler's own evaluation."""
    from skewmag._cdef import CONSTANTS

    include = os.path.join(os.path.dirname(GEN), "..", "..", "..", "include")
    numeric = {k: v for k, v in CONSTANTS.items() if isinstance(v, (int, float))}
    src = ['#include <stdio.h>', '#include "skewmag/skewmag.h"', "int main(void) {"]
    for name, value in numeric.items():
        fmt = "%.17g" if isinstance(value, float) else "%lld"
        cast = "(double)" if isinstance(value, float) else "(long long)"
        src.append('  printf("%s %s\\n", %s(%s));' % (name, fmt, cast, name))
    src.append("  return 0;\n}")
    c_file = tmp_path / "consts.c"
    c_file.write_text("\n".join(src))
    exe = tmp_path / "consts"
    cc = os.environ.get("CC") or "cc"
    done = subprocess.run([cc, "-std=c11", "-I", include, str(c_file), "-o", str(exe)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    # The sanitizer runtime preloaded into this python is not for this child.
    env = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True, env=env).stdout
    got = {line.split()[0]: float(line.split()[1]) for line in out.splitlines()}
    assert got.keys() == numeric.keys()
    for name, value in numeric.items():
        assert got[name] == value, name
