// The Linux I2C backend's failure paths on this machine (no I2C hardware needed): the errors
// must name the step, the path, the address and errno in words, with a hint where one helps.
// The success path runs over the i2c-sim preload (tools/i2c-sim-preload).
#include "magcald/i2c/linux_device.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <fcntl.h>
#include <unistd.h>

namespace magcald::i2c {
namespace {

using ::testing::HasSubstr;

TEST(LinuxDevice, AMissingBusSaysSoAndHowToGetOne) {
    try {
        LinuxDevice device("/dev/i2c-magcald-test-missing", 0x1E);
        FAIL() << "opened a bus that does not exist";
    } catch (const BusError& error) {
        EXPECT_EQ(error.error_number(), ENOENT);
        const std::string text = error.what();
        EXPECT_THAT(text, HasSubstr("opening /dev/i2c-magcald-test-missing for address 0x1e failed: "
                                    "No such file or directory (errno 2)"));
        EXPECT_THAT(text, HasSubstr("modprobe i2c-dev"));
        EXPECT_THAT(text, HasSubstr("raspi-config"));
    }
}

TEST(LinuxDevice, AFileThatIsNotAnI2cDeviceFailsTheFunctionsQuery) {
    try {
        LinuxDevice device("/dev/null", 0x1E);
        FAIL() << "/dev/null passed as an I2C bus";
    } catch (const BusError& error) {
        EXPECT_EQ(error.error_number(), ENOTTY);
        EXPECT_THAT(error.what(), HasSubstr("asking /dev/null for its I2C functions"));
        EXPECT_THAT(error.what(), HasSubstr("on /dev/null address 0x1e failed: Inappropriate ioctl for device (errno 25)"));
    }
}

TEST(LinuxDevice, ADirectoryCannotBeOpenedForWriting) {
    try {
        LinuxDevice device("/", 0x0D);
        FAIL();
    } catch (const BusError& error) {
        EXPECT_EQ(error.error_number(), EISDIR);
        EXPECT_THAT(error.what(), HasSubstr("opening / for address 0x0d failed: Is a directory (errno 21)"));
    }
}

}  // namespace
}  // namespace magcald::i2c
