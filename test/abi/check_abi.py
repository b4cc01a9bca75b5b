#!/usr/bin/env python3
"""Fails when a libskewmag build breaks the ABI of a stored release baseline.

usage: check_abi.py LIB.so HEADERS_DIR WORK_DIR BASELINE.abi...

Compatible, and passed: new functions, new enumerators (libabigail files
them as harmless), and fields appended at the end of a struct whose first
member is `uint32_t struct_size` (this includes the skewmag_api table).
Everything else abidiff reports fails: a removed function, a changed
parameter or return type, a changed field (type, offset, name), a field
inserted before the end, a renumbered enumerator, a struct that shrank.

Appended fields are accepted by comparing what an old host can see: in the
current ABI each size-versioned struct is cut back to the baseline's size
before abidiff runs, so the old prefix must be identical member for member.
(libabigail's `has_data_member_inserted_at = end` suppression is not used:
it also hides a changed member type in a struct that grew at its end.) A
field placed in the old tail padding is not cut and fails: an old caller's
struct_size could not tell it apart.
"""
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))


def versioned_structs(tree):
    """{name: size in bits} of complete structs whose member at offset 0 is struct_size."""
    out = {}
    for decl in tree.iter('class-decl'):
        if decl.get('is-declaration-only') == 'yes' or decl.get('size-in-bits') is None:
            continue
        members = decl.findall('data-member')
        if not members or members[0].get('layout-offset-in-bits') != '0':
            continue
        var = members[0].find('var-decl')
        if var is not None and var.get('name') == 'struct_size':
            out[decl.get('name')] = int(decl.get('size-in-bits'))
    return out


def cut_back(tree, old_sizes):
    """Drops members appended past each versioned struct's old size; returns a report."""
    grown = {}
    for decl in tree.iter('class-decl'):
        name, size = decl.get('name'), decl.get('size-in-bits')
        if name not in old_sizes or size is None or int(size) <= old_sizes[name]:
            continue
        old = old_sizes[name]
        appended = [m for m in decl.findall('data-member')
                    if int(m.get('layout-offset-in-bits', '0')) >= old]
        if not appended:
            continue  # grown by a change inside: leave it to abidiff, size and all
        for m in appended:
            decl.remove(m)
        decl.set('size-in-bits', str(old))
        grown[name] = (old // 8, int(size) // 8,
                       [m.find('var-decl').get('name') for m in appended])
    return grown


def abidiff(*args):
    r = subprocess.run(['abidiff', *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       universal_newlines=True)
    return r.returncode, r.stdout


def main(argv):
    if len(argv) < 5:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    lib, headers, work, baselines = argv[1], argv[2], argv[3], argv[4:]
    os.makedirs(work, exist_ok=True)
    current = os.path.join(work, 'current.abi')
    if subprocess.run(['sh', os.path.join(HERE, 'abi_dump.sh'), lib, headers, current]).returncode:
        print('abidw could not read %s' % lib, file=sys.stderr)
        return 1
    failed = False
    for base in baselines:
        label = os.path.basename(base)
        tree = ET.parse(current)
        grown = cut_back(tree, versioned_structs(ET.parse(base)))
        seen_by_old = os.path.join(work, 'current-as-seen-by-' + label)
        tree.write(seen_by_old, encoding='unicode')

        # Verdict: everything but additions must be unchanged.
        rc, report = abidiff('--no-added-syms', base, seen_by_old)
        ok = rc == 0
        # abidiff's exit status is a bit set: 1 error, 2 usage, 4 change, 8 incompatible.
        verdict = ('compatible' if ok else 'abidiff could not compare (exit %d)' % rc
                   if rc & 3 else 'INCOMPATIBLE (abidiff exit %d)' % rc)
        print('== %s vs %s: %s' % (lib, label, verdict))
        if report.strip():
            print(report.rstrip())
        for name, (old, new, fields) in sorted(grown.items()):
            print('  appended to %s (%d -> %d bytes): %s' % (name, old, new, ', '.join(fields)))
        if ok:
            _, added = abidiff('--added-fns', '--added-vars', base, current)
            lines = [l for l in added.splitlines() if l.strip().startswith('[A]')]
            print('  added functions/variables: %d' % len(lines))
            for l in lines:
                print('    ' + l.strip())
        failed |= not ok
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
