"""tools/doctor.sh names a Debian package for each missing command; tools/setup.sh installs its
list. Every package doctor.sh can name must be in setup.sh's list, or `make doctor` would tell a
new user to install something that `make` (setup.sh) never installs.

Both arrays are read by bash itself (the `tools=(...)` and `apt_pkgs=(...)` blocks evaluated,
comments and quoting as bash sees them), plus the packages of doctor.sh's own `apt-get install
PKG` lines; the bound is set inclusion, exact.
"""
import os
import re
import subprocess

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def bash_array(script, name):
    """The elements of the array `name=(...)` of tools/<script>, as bash evaluates the block."""
    prog = (f'eval "$(sed -n \'/^{name}=(/,/^)/p\' tools/{script})"; '
            f'printf "%s\\n" "${{{name}[@]}}"')
    r = subprocess.run(["bash", "-c", prog], cwd=TOP, capture_output=True, text=True, check=True)
    return [ln for ln in r.stdout.splitlines() if ln.strip()]


def test_every_doctor_package_is_installed_by_setup():
    rows = bash_array("doctor.sh", "tools")
    assert len(rows) > 20  # the block was found and read
    named = {row.split()[1] for row in rows}
    with open(os.path.join(TOP, "tools", "doctor.sh")) as f:
        named |= set(re.findall(r"apt-get install ([a-z0-9][a-z0-9.+-]*)", f.read()))
    installed = set(bash_array("setup.sh", "apt_pkgs"))
    assert "build-essential" in installed and "python3-venv" in installed
    assert named - installed == set(), f"named by doctor.sh, not installed by setup.sh: {sorted(named - installed)}"
