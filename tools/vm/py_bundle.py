"""Packs the Python that a test needs into a directory the CAN test VM can run (tools/vm/run.sh
copies files, the guest has busybox and no Python):

    py_bundle.py OUTDIR [--path DIR]... [--root DIR]... [--pytest TESTFILE] MODULE...

imports each MODULE (with every --path DIR first on sys.path) and, with --pytest, collects
TESTFILE as `pytest --collect-only` does, in this process; then writes what got loaded:

    OUTDIR/lib/python311.zip          the .py files of every top-level package or module loaded
                                      (whole packages, so that their lazy imports are there too),
                                      from the standard library and the site-packages alike,
                                      and every --root DIR (the project's packages: tools/),
                                      but nothing from a --path DIR (the caller copies its files)
    OUTDIR/lib/python3.11/lib-dynload every extension module (.so) of the standard library loaded
    OUTDIR/files                      one line per file to copy to the guest, HOSTPATH:GUESTPATH
                                      relative to OUTDIR's guest root: the interpreter as
                                      bin/python3, the zip, each .so (tools/vm/run.sh --file then
                                      copies their shared libraries too)

In the guest, PYTHONHOME=ROOT and ROOT/bin/python3 find the standard library in the zip, as an
installed Python finds its own lib/python311.zip. Extension modules of site-packages (wrapt's
_wrappers) are left out: the packages that have them fall back to pure Python. The interpreter
must be the one running this (the same version as the .py files). Exit status 0, or 1 with one
line naming the module that did not import.
"""
import importlib
import os
import sys
import sysconfig
import zipfile


def roots(extra):
    """The directories that modules are found under: the standard library, the site-packages and
    extra (the longest first, so that site-packages inside the stdlib tree wins)."""
    paths = {sysconfig.get_paths()[k] for k in ("stdlib", "platstdlib", "purelib", "platlib")}
    paths |= set(extra)
    return sorted((os.path.realpath(p) for p in paths), key=len, reverse=True)


def where(path, bases):
    real = os.path.realpath(path)
    for b in bases:
        if real.startswith(b + os.sep):
            return b, os.path.relpath(real, b)
    return None, None


def collect(skip, extra):
    """(py sources {archive name: host path}, extension modules [host path]) of sys.modules."""
    bases = roots(extra)
    py, so = {}, []
    for m in list(sys.modules.values()):
        f = getattr(m, "__file__", None)
        if not f or any(os.path.realpath(f).startswith(s + os.sep) for s in skip):
            continue
        base, rel = where(f, bases)
        if base is None:
            continue
        if f.endswith(".so"):
            if os.path.basename(os.path.dirname(rel)) == "lib-dynload":
                so.append(os.path.realpath(f))
            continue
        top = rel.split(os.sep)[0]
        if os.path.isdir(os.path.join(base, top)):
            for d, _, names in os.walk(os.path.join(base, top)):
                for n in names:
                    if n.endswith(".py"):
                        p = os.path.join(d, n)
                        py[os.path.relpath(p, base)] = p
        elif top.endswith(".py"):
            py[top] = os.path.join(base, top)
    return py, sorted(set(so))


def main(argv):
    out, paths, extra, test, mods = None, [], [], None, []
    it = iter(argv)
    for a in it:
        if a == "--path":
            paths.append(os.path.realpath(next(it)))
        elif a == "--root":
            extra.append(os.path.realpath(next(it)))
        elif a == "--pytest":
            test = next(it)
        elif out is None:
            out = a
        else:
            mods.append(a)
    if out is None:
        print("py_bundle: usage: py_bundle.py OUTDIR [--path DIR]... [--root DIR]... [--pytest TESTFILE] MODULE...")
        return 2
    sys.path[:0] = paths + extra
    for m in mods:
        try:
            importlib.import_module(m)
        except Exception as e:  # one line, whatever the import raised
            print(f"py_bundle: import {m} failed: {type(e).__name__}: {e}")
            return 1
    if test:
        import pytest
        rc = pytest.main(["--collect-only", "-q", "-p", "no:cacheprovider", test])
        if rc != 0:
            print(f"py_bundle: pytest could not collect {test} (status {rc})")
            return 1
    py, so = collect(paths, extra)
    ver = f"{sys.version_info[0]}{sys.version_info[1]}"
    lib = os.path.join(out, "lib")
    dyn = os.path.join(lib, f"python{sys.version_info[0]}.{sys.version_info[1]}", "lib-dynload")
    os.makedirs(dyn, exist_ok=True)
    zpath = os.path.join(lib, f"python{ver}.zip")
    with zipfile.ZipFile(zpath, "w", zipfile.ZIP_DEFLATED) as z:
        for name in sorted(py):
            z.write(py[name], name)
    lines = [f"{os.path.realpath(sys.executable)}:bin/python3",
             f"{os.path.abspath(zpath)}:lib/python{ver}.zip"]
    for f in so:
        lines.append(f"{f}:{os.path.relpath(os.path.join(dyn, os.path.basename(f)), out)}")
    with open(os.path.join(out, "files"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print(f"py_bundle: {len(py)} modules ({os.path.getsize(zpath) // 1024} KiB zipped), "
          f"{len(so)} extension modules")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
