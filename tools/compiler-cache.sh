# Sourced by the build scripts (tools/test.sh, tools/fuzz.sh, tools/cross-test.sh): sets
# compiler_cache_args to the cmake arguments that put ccache in front of the compiler when it
# is installed (tools/deps.sh installs it), or that take it away again when it is not.
#
# Why: CI builds a fresh clone each time, on a machine that has built the same sources before;
# ccache's cache lives outside the clone (~/.cache/ccache), so an unchanged file is not compiled
# again. It never changes a result: ccache's key is the preprocessed source, the compiler and
# every flag. CCACHE_BASEDIR makes the clone's paths relative so that two clones share entries;
# CCACHE_NOHASHDIR lets the -g builds share them too (their debug info then names the folder of
# the clone that first compiled the file: only a debugger's source lookup notices).
# MAGCALD_NO_CCACHE=1 builds without it (to measure a fresh machine's compile, say).
# shellcheck shell=bash
compiler_cache_args=(-DCMAKE_CXX_COMPILER_LAUNCHER=)
if [ "${MAGCALD_NO_CCACHE:-0}" != 1 ] && command -v ccache >/dev/null 2>&1; then
    export CCACHE_BASEDIR="${top:?set top before sourcing compiler-cache.sh}"
    export CCACHE_NOHASHDIR=1
    export CCACHE_MAXSIZE="${CCACHE_MAXSIZE:-5G}"
    compiler_cache_args=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
