# Sourced by the build scripts (tools/test.sh, tools/demo.sh, tools/fuzz.sh,
# tools/cross-test.sh): how they build.
# shellcheck shell=bash

# Ninja, when installed (tools/deps.sh installs it), for the build trees these scripts create.
# Why: with make, CMake compiles a library's files only once the libraries it links are built,
# so the layers' chain (core, then sys, chip, io, service, cli) left one of the two cores idle
# for a third of the build; Ninja compiles every file as soon as the headers are there.
# Measured on the 2-core machine, the Release build with its tests from nothing: 271 s with
# make, 197 s with Ninja (docs/development.md, "Build and test time"). A tree configured
# before keeps its generator (CMake reads it from the tree's cache), so nothing breaks in a
# developer's old build/. CMAKE_GENERATOR set by the caller wins.
if [ -z "${CMAKE_GENERATOR:-}" ] && command -v ninja >/dev/null 2>&1; then
    export CMAKE_GENERATOR=Ninja
fi

# compiler_cache_args: the cmake arguments that put ccache in front of the compiler when it is
# installed (tools/deps.sh installs it), or that take it away again when it is not.
# Why: CI builds a fresh clone each time, on a machine that has built the same sources before;
# ccache's cache lives outside the clone (~/.cache/ccache), so an unchanged file is not compiled
# again. It never changes a result: ccache's key is the preprocessed source, the compiler and
# every flag. CCACHE_BASEDIR makes the clone's paths relative so that two clones share entries;
# CCACHE_NOHASHDIR lets the -g builds share them too (their debug info then names the folder of
# the clone that first compiled the file: only a debugger's source lookup notices).
# MAGCALD_NO_CCACHE=1 builds without it (to measure a fresh machine's compile, say).
compiler_cache_args=(-DCMAKE_CXX_COMPILER_LAUNCHER=)
if [ "${MAGCALD_NO_CCACHE:-0}" != 1 ] && command -v ccache >/dev/null 2>&1; then
    export CCACHE_BASEDIR="${top:?set top before sourcing build-env.sh}"
    export CCACHE_NOHASHDIR=1
    export CCACHE_MAXSIZE="${CCACHE_MAXSIZE:-5G}"
    compiler_cache_args=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
