// The paths of this source and build tree that the tests need, from one generated file
// (build/tests/test_paths.cpp, from tests/test_paths.cpp.in). They are not -D flags: a flag
// naming the clone's folder makes every test file's compile command differ between two clones
// of one commit, and ccache could reuse none of them (CI builds a fresh clone each run).
#pragma once

namespace magcald::test_paths {

const char* source_dir();        // the top of the source tree (conf/, systemd/, src/)
const char* data_dir();          // tests/data
const char* magcald_binary();    // the built magcald
const char* dbus_test_config();  // tests/integration/dbus-test.conf
const char* interface_xml();     // the build's generated org.magcald.Magnetometer1.xml
const char* examples_dir();      // examples/
const char* i2c_sim_preload();   // the LD_PRELOAD i2c-dev emulation; "" when the build has none
bool daemon_is_sanitized();       // the build's magcald and layers run under ASan and UBSan

}  // namespace magcald::test_paths
