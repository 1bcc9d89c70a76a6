#!/usr/bin/env bash
# Prepare a fresh Debian machine for this project (idempotent):
#   * Debian packages: libclang-dev (bindgen in fmi-sys), gcc, binutils (nm,
#     objdump), python3-venv, libtbb12 (Ecos, through ecospy), valgrind (the
#     memory tests); installed with
#     apt-get when run as root or with sudo, otherwise the exact missing
#     packages are named and it stops;
#   * Rust: cargo must be on PATH (https://rustup.rs); it is not installed here;
#   * Python: .venv with the pinned requirements.txt and the auvsim package
#     (python/pyproject.toml) installed editable, with its console script.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

if ! command -v cargo >/dev/null 2>&1; then
    echo "setup: cargo not found. Install Rust >= 1.85 (https://rustup.rs), then rerun." >&2
    exit 1
fi

missing=()
has_libclang() {
    [ -n "${LIBCLANG_PATH:-}" ] && return 0
    # libclang itself, not libclang-cpp (which some base images carry alone)
    compgen -G "/usr/lib/llvm-*/lib/libclang.so*" >/dev/null \
        || compgen -G "/usr/lib/x86_64-linux-gnu/libclang.so*" >/dev/null \
        || compgen -G "/usr/lib/x86_64-linux-gnu/libclang-[0-9]*.so*" >/dev/null
}
has_libclang || missing+=(libclang-dev)
command -v cc >/dev/null 2>&1 || missing+=(gcc)
command -v nm >/dev/null 2>&1 && command -v objdump >/dev/null 2>&1 || missing+=(binutils)
command -v python3 >/dev/null 2>&1 || missing+=(python3)
python3 -c "import ensurepip, venv" >/dev/null 2>&1 || missing+=(python3-venv)
/sbin/ldconfig -p 2>/dev/null | grep -q 'libtbb\.so\.12' || missing+=(libtbb12)
command -v valgrind >/dev/null 2>&1 || missing+=(valgrind)

if [ ${#missing[@]} -gt 0 ]; then
    if [ "$(id -u)" = 0 ]; then sudo=""; elif command -v sudo >/dev/null 2>&1; then sudo="sudo"; else
        echo "setup: missing Debian packages: ${missing[*]}" >&2
        echo "setup: run as root: apt-get install -y ${missing[*]}" >&2
        exit 1
    fi
    echo "setup: installing ${missing[*]}"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
fi

if [ ! -x .venv/bin/python ] || ! cmp -s requirements.txt .venv/.requirements.txt; then
    echo "setup: creating .venv from requirements.txt"
    python3 -m venv .venv
    .venv/bin/python -m pip install --quiet --disable-pip-version-check -r requirements.txt
    cp requirements.txt .venv/.requirements.txt
fi
# The auvsim package itself, editable (python/pyproject.toml): its
# dependencies are the locked set above, its build backend the venv's own
# setuptools, so nothing more is fetched.
if [ ! -x .venv/bin/auvsim ] || ! cmp -s python/pyproject.toml .venv/.pyproject.toml; then
    echo "setup: installing the auvsim package (editable, python/)"
    .venv/bin/python -m pip install --quiet --disable-pip-version-check --no-deps \
        --no-build-isolation -e python
    cp python/pyproject.toml .venv/.pyproject.toml
fi
