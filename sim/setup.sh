#!/usr/bin/env bash
# MuJoCo's shared library and headers for ffp-sim, from the `mujoco` wheel on
# PyPI (the wheel ships libmujoco.so.X plus its headers; the Rust bindings
# link `libmujoco.so`, so a link of that name is made). Unpacked into
# sim/.mujoco/ (ignored by git); .cargo/config.toml points the bindings'
# build script there. Idempotent; prints nothing on success.
set -euo pipefail
cd "$(dirname "$0")"

VERSION=3.17.0
DEST=.mujoco
LIB="$DEST/lib/libmujoco.so.$VERSION"

if [ -f "$LIB" ] && [ -L "$DEST/lib/libmujoco.so" ] && [ -f "$DEST/include/mujoco/mujoco.h" ]; then
    exit 0
fi

PYTHON=${PYTHON:-python3}
if ! "$PYTHON" -m pip --version >/dev/null 2>&1; then
    echo "sim/setup.sh: needs $PYTHON with pip (to fetch the mujoco wheel from PyPI)" >&2
    exit 1
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if ! "$PYTHON" -m pip download --quiet --disable-pip-version-check --no-deps \
        --only-binary=:all: --dest "$work" "mujoco==$VERSION" >"$work/pip.log" 2>&1; then
    cat "$work/pip.log" >&2
    echo "sim/setup.sh: pip could not fetch mujoco==$VERSION" >&2
    exit 1
fi
wheel=$(ls "$work"/mujoco-"$VERSION"-*.whl)
"$PYTHON" - "$wheel" "$work/unpacked" <<'PY'
import sys, zipfile
wheel, out = sys.argv[1], sys.argv[2]
with zipfile.ZipFile(wheel) as z:
    for name in z.namelist():
        if name.startswith("mujoco/libmujoco.so") or name.startswith("mujoco/include/"):
            z.extract(name, out)
PY
rm -rf "$DEST.tmp"
mkdir -p "$DEST.tmp/lib"
cp "$work/unpacked/mujoco/libmujoco.so.$VERSION" "$DEST.tmp/lib/"
ln -s "libmujoco.so.$VERSION" "$DEST.tmp/lib/libmujoco.so"
cp -r "$work/unpacked/mujoco/include" "$DEST.tmp/include"
rm -rf "$DEST"
mv "$DEST.tmp" "$DEST"
