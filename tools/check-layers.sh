#!/bin/sh
# The layering as the linker sees it: each magcald_layer_check_<layer> program (built from the
# layer's whole archive and its declared dependencies only, see src/CMakeLists.txt) may need
# no shared library beyond the ones its arrows allow. The pure core links nothing but the C
# and C++ runtimes and libfmt (text formatting, no I/O): not libsystemd or libi2c.
# And the layering as the compiler sees it: with only the core's include view, a core header
# compiles and a service header is not found.
# Usage: tools/check-layers.sh BUILD_DIR [CXX]
set -eu
build=${1:?usage: check-layers.sh BUILD_DIR [CXX]}
cxx=${2:-c++}
runtime="libstdc++ libm libgcc_s libc ld-linux"
# Sanitizer builds add their runtimes to every program.
runtime="$runtime libasan libubsan"
status=0
check() {  # layer allowed-extra-libraries...
    layer=$1; shift
    program="$build/src/magcald_layer_check_$layer"
    [ -x "$program" ] || { echo "check-layers: $program is missing" >&2; exit 2; }
    needed=$(readelf -d "$program" | sed -n 's/.*Shared library: \[\([^].]*\)\..*/\1/p')
    for library in $needed; do
        case " $runtime $* " in
            *" $library "*) ;;
            *) echo "check-layers: layer $layer links $library, which its arrows do not allow" >&2; status=1 ;;
        esac
    done
    echo "check-layers: $layer needs: $(echo $needed | tr '\n' ' ')"
}
check core libfmt
check sys libfmt
check sim libfmt
check chip libfmt
check i2c_linux libfmt libi2c
check io libfmt libi2c
check service libfmt libi2c libsystemd
check cli libfmt libi2c libsystemd

probe=$(mktemp -d)
trap 'rm -rf "$probe"' EXIT
view="-I$build/layers/core -isystem /usr/include/eigen3 -std=c++20 -fsyntax-only"
echo '#include "magcald/core/heading.hpp"' >"$probe/allowed.cpp"
echo '#include "magcald/service/config.hpp"' >"$probe/forbidden.cpp"
if ! $cxx $view "$probe/allowed.cpp" 2>"$probe/allowed.log"; then
    cat "$probe/allowed.log" >&2
    echo "check-layers: a core header does not compile with the core's view" >&2
    status=1
fi
if $cxx $view "$probe/forbidden.cpp" 2>"$probe/forbidden.log"; then
    echo "check-layers: the core's view lets a service header through" >&2
    status=1
elif ! grep -q "magcald/service/config.hpp: No such file" "$probe/forbidden.log"; then
    cat "$probe/forbidden.log" >&2
    echo "check-layers: the forbidden include failed for another reason" >&2
    status=1
else
    echo "check-layers: the core's include view hides the service layer"
fi
exit $status
