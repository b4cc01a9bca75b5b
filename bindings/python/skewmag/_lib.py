"""Loads libskewmag with cffi in ABI mode: nothing is compiled, the
declarations come from _cdef.py, which is generated from the real header.

The library is $SKEWMAG_LIBRARY when set (a path to libskewmag.so.1),
otherwise "libskewmag.so.1" through the dynamic loader's search path
(LD_LIBRARY_PATH, the ld.so cache: an installed library).
"""
import os

import cffi

from ._cdef import CDEF, CONSTANTS

SONAME = "libskewmag.so.%d" % CONSTANTS["SKEWMAG_VERSION_MAJOR"]

ffi = cffi.FFI()
ffi.cdef(CDEF)


def _load():
    path = os.environ.get("SKEWMAG_LIBRARY") or SONAME
    try:
        return ffi.dlopen(path)
    except OSError as e:
        raise ImportError(
            "skewmag: cannot load %s (%s); set SKEWMAG_LIBRARY to the library's path "
            "or put its directory on LD_LIBRARY_PATH" % (path, e)) from e


lib = _load()
