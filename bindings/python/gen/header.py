"""Reads include/skewmag/skewmag.h the way generated bindings need it.

The header is the only source of declarations: it is run through the C
preprocessor (so every capability header it includes comes along), with the
export attribute compiled away and the standard headers replaced by empty
ones (cffi and pycparser know uint32_t, size_t and bool themselves, and
glibc's own headers carry extensions they cannot parse). Used by
make_cdef.py (Python) and by bindings/rust/abi_guard (the cbindgen check).
"""
import ast
import operator
import os
import re
import subprocess
import tempfile

# Standard headers a public header may include; anything else is an error
# in the preprocessor, which is what we want to hear about.
FAKE_STD_HEADERS = ("stddef.h", "stdint.h", "stdbool.h")

_MACRO_RE = re.compile(r"^#define (SKEWMAG_\w+)(?: (.*))?$")


def repo_root():
    return os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))


def default_header():
    return os.path.join(repo_root(), "include", "skewmag", "skewmag.h")


def _run_cpp(cc, include_dir, source, extra=()):
    with tempfile.TemporaryDirectory() as fake:
        for name in FAKE_STD_HEADERS:
            open(os.path.join(fake, name), "w").close()
        cmd = [cc, "-E", "-P", "-nostdinc", "-I", fake, "-I", include_dir,
               "-DSKEWMAG_STATIC_DEFINE", "-D__attribute__(x)=", *extra, "-x", "c", "-"]
        done = subprocess.run(cmd, input=source, capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError("preprocessing the header failed:\n" + done.stderr)
        return done.stdout


def _include_line(header, include_dir):
    return '#include "%s"\n' % os.path.relpath(header, include_dir)


def declarations(header=None, include_dir=None, cc="cc"):
    """The header's declarations after preprocessing, one per line group,
    with indentation and blank lines normalised away so that the text does
    not depend on the preprocessor's whitespace habits."""
    header = header or default_header()
    include_dir = include_dir or os.path.dirname(os.path.dirname(header))
    text = _run_cpp(cc, include_dir, _include_line(header, include_dir))
    lines = [re.sub(r"\s+", " ", line).strip() for line in text.splitlines()]
    return "\n".join(line for line in lines if line) + "\n"


_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Mod: operator.mod, ast.LShift: operator.lshift, ast.RShift: operator.rshift,
           ast.BitOr: operator.or_, ast.BitAnd: operator.and_, ast.BitXor: operator.xor}
_UNOPS = {ast.USub: operator.neg, ast.UAdd: operator.pos, ast.Invert: operator.invert}


def _eval(node):
    if isinstance(node, ast.Expression):
        return _eval(node.body)
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float, str)):
        return node.value
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNOPS:
        return _UNOPS[type(node.op)](_eval(node.operand))
    if isinstance(node, ast.BinOp):
        a, b = _eval(node.left), _eval(node.right)
        if isinstance(node.op, ast.Div):
            # C division: integers truncate toward zero.
            if isinstance(a, int) and isinstance(b, int):
                return abs(a) // abs(b) * (1 if (a < 0) == (b < 0) else -1)
            return a / b
        if type(node.op) in _BINOPS:
            return _BINOPS[type(node.op)](a, b)
    raise ValueError("not a constant expression")


def _value(expansion):
    """A C constant expression as Python int/float/str, or None when it is
    not one (empty include guards, casts, attribute macros)."""
    text = expansion.strip()
    if not text:
        return None
    if re.fullmatch(r'"(?:[^"\\]|\\.)*"', text):
        return ast.literal_eval(text)
    text = re.sub(r"\b(0[xX][0-9a-fA-F]+|[0-9]+)[uUlL]+\b", r"\1", text)
    text = re.sub(r"\b0([0-7]+)\b", r"0o\1", text)
    try:
        return _eval(ast.parse(text, mode="eval"))
    except (SyntaxError, ValueError, TypeError, ZeroDivisionError):
        return None


def macros(header=None, include_dir=None, cc="cc"):
    """Every object-like SKEWMAG_* macro whose value is a constant: name ->
    int, float or str, sorted by name."""
    header = header or default_header()
    include_dir = include_dir or os.path.dirname(os.path.dirname(header))
    include = _include_line(header, include_dir)
    names = []
    for line in _run_cpp(cc, include_dir, include, extra=("-dM",)).splitlines():
        m = _MACRO_RE.match(line)
        if m and m.group(1) != "SKEWMAG_STATIC_DEFINE":  # ours, from the command line
            names.append(m.group(1))
    # The name goes in quotes so that it is not expanded itself.
    probe = include + "".join('@@ "%s" @@ %s\n' % (n, n) for n in names)
    values = {}
    for line in _run_cpp(cc, include_dir, probe).splitlines():
        m = re.match(r'^@@ "(\w+)" @@(.*)$', line.strip())
        if m:
            v = _value(m.group(2))
            if v is not None:
                values[m.group(1)] = v
    return dict(sorted(values.items()))
