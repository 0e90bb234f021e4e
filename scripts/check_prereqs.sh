#!/bin/sh
# Checks what `make setup` needs from the machine: Python >= 3.11 with venv and its C headers,
# and a working C compiler. Prints one clear line and exits 1 on the first thing missing.
# Usage: scripts/check_prereqs.sh PYTHON CC
python=${1:-python3}
cc=${2:-cc}

fail() {
    echo "make setup: error: $*" >&2
    exit 1
}

command -v "$python" >/dev/null 2>&1 ||
    fail "'$python' not found: install Python >= 3.11 (or run make PYTHON=/path/to/python3)"
problem=$("$python" -c '
import importlib.util, os, sys, sysconfig
if sys.version_info < (3, 11):
    print("Python >= 3.11 is required (numpy 2.4, rerun-sdk 0.41), this is %d.%d: "
          "run make PYTHON=python3.11" % sys.version_info[:2])
elif not (importlib.util.find_spec("venv") and importlib.util.find_spec("ensurepip")):
    print("no venv/ensurepip module: install it (Debian/Ubuntu: apt-get install python3-venv)")
elif not os.path.isfile(os.path.join(sysconfig.get_paths()["include"], "Python.h")):
    print("no Python.h: install the headers (Debian/Ubuntu: apt-get install python3-dev)")
' 2>&1) || problem="'$python' does not run: $problem"
[ -z "$problem" ] || fail "$python: $problem"
command -v "$cc" >/dev/null 2>&1 ||
    fail "C compiler '$cc' not found: install one (Debian/Ubuntu: apt-get install build-essential) or run make CC=gcc"
tmp=$(mktemp -d) || fail 'cannot create a temporary directory'
printf 'int main(void) { return 0; }\n' >"$tmp/t.c"
if ! "$cc" "$tmp/t.c" -o "$tmp/t" >/dev/null 2>&1; then
    rm -rf "$tmp"
    fail "C compiler '$cc' cannot build a trivial program: check the compiler installation"
fi
rm -rf "$tmp"
