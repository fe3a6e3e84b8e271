#!/bin/sh
# Debian packages the project uses where the machine allows it (root with apt):
#   libllvm19  Mitsuba's LLVM variants need libLLVM >= 16 (Debian 12's default 15 crashes
#              with "Cannot select ... fminimum"); without it validation uses scalar_rgb.
#   g++        compiles the lecture's business-card program for the comparison test.
# Anything that fails here is reported and skipped: the tracer itself needs none of it.
set -u
need=""
for pkg in libllvm19 g++; do
    dpkg -s "$pkg" >/dev/null 2>&1 || need="$need $pkg"
done
[ -z "$need" ] && exit 0
if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
    echo "note: not root or no apt-get; skipping Debian packages:$need"
    exit 0
fi
echo "installing Debian packages:$need"
(apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $need >/dev/null) \
    || echo "note: could not install$need; continuing without"
exit 0
