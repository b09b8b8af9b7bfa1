// The words for an address a kernel driver owns (I2C_SLAVE failing with EBUSY): read from a
// sysfs tree built in a temporary directory, with the driver link the kernel makes.
#include "magcald/i2c/linux_device.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdlib.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace magcald::i2c::test_kernel_driver_hint {
namespace {

namespace kdh_fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

class KernelDriverHint : public ::testing::Test {
protected:
    void SetUp() override {
        std::string pattern = (kdh_fs::temp_directory_path() / "magcald-sysfs-XXXXXX").string();
        ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
        root_ = pattern;
    }
    void TearDown() override { kdh_fs::remove_all(root_); }

    // <root>/bus/i2c/devices/<node>/driver -> <root>/bus/i2c/drivers/<driver>, as the kernel links it.
    void bind(const std::string& node, const std::string& driver) {
        const kdh_fs::path drivers = root_ / "bus/i2c/drivers" / driver;
        const kdh_fs::path device = root_ / "bus/i2c/devices" / node;
        kdh_fs::create_directories(drivers);
        kdh_fs::create_directories(device);
        kdh_fs::create_directory_symlink("../../../../bus/i2c/drivers/" + driver, device / "driver");
    }
    void unbound_node(const std::string& node) { kdh_fs::create_directories(root_ / "bus/i2c/devices" / node); }

    kdh_fs::path root_;
};

TEST_F(KernelDriverHint, NamesTheMpuDriverItsOverlayAndTheUnbindCommand) {
    bind("1-0068", "inv-mpu6050-i2c");
    const std::string text = kernel_driver_hint(root_.string(), 1, 0x68);
    EXPECT_THAT(text, HasSubstr("a kernel driver owns address 0x68 on bus 1"));
    EXPECT_THAT(text, HasSubstr((root_ / "bus/i2c/devices/1-0068").string() + " is bound to inv-mpu6050-i2c"));
    EXPECT_THAT(text, HasSubstr("is bound to inv-mpu6050-i2c, the kernel's IIO driver for the MPU6050 family; "
                                "`i2cdetect -y 1` shows UU there"));
    EXPECT_THAT(text, HasSubstr("dtoverlay=mpu6050"));
    EXPECT_THAT(text, HasSubstr("/boot/firmware/config.txt"));
    EXPECT_THAT(text, HasSubstr("/boot/config.txt"));
    EXPECT_THAT(text, HasSubstr("reboot"));
    EXPECT_THAT(text, HasSubstr("echo 1-0068 | sudo tee /sys/bus/i2c/drivers/inv-mpu6050-i2c/unbind"));
    EXPECT_THAT(text, HasSubstr("a magnetometer behind it, as on a GY-86/87, stays reachable"));
}

TEST_F(KernelDriverHint, IsGenericOverTheDriverFoundAndTheBus) {
    bind("3-0053", "adxl345_i2c");
    const std::string text = kernel_driver_hint(root_.string(), 3, 0x53);
    EXPECT_THAT(text, HasSubstr("is bound to adxl345_i2c"));
    EXPECT_THAT(text, HasSubstr("`i2cdetect -y 3`"));
    EXPECT_THAT(text, HasSubstr("echo 3-0053 | sudo tee /sys/bus/i2c/drivers/adxl345_i2c/unbind"));
    EXPECT_THAT(text, HasSubstr("the dtoverlay= line that declares this device"));
    EXPECT_THAT(text, Not(HasSubstr("mpu6050")));
    EXPECT_THAT(text, Not(HasSubstr("GY-86")));
}

TEST_F(KernelDriverHint, EveryDriverMagcaldMayMeetIsNamedWithItsOwnUnbindPath) {
    const std::vector<std::pair<std::string, std::uint8_t>> drivers{
        {"hmc5843", 0x1E}, {"hmc5843_i2c", 0x1E}, {"adxl34x", 0x1D}, {"qmc5883l", 0x0D}, {"some-new-driver", 0x69}};
    for (const auto& [driver, address] : drivers) {
        const kdh_fs::path saved = root_;
        root_ = root_ / driver;  // a tree of its own per driver
        char node[8];
        std::snprintf(node, sizeof node, "1-%04x", address);
        bind(node, driver);
        const std::string text = kernel_driver_hint(root_.string(), 1, address);
        EXPECT_THAT(text, HasSubstr("is bound to " + driver)) << driver;
        EXPECT_THAT(text, HasSubstr(std::string("echo ") + node + " | sudo tee /sys/bus/i2c/drivers/" + driver +
                                    "/unbind"))
            << driver;
        root_ = saved;
    }
}

TEST_F(KernelDriverHint, WithoutADriverLinkItSaysSoAndNamesNoDriver) {
    unbound_node("1-0068");
    const std::string text = kernel_driver_hint(root_.string(), 1, 0x68);
    EXPECT_THAT(text, HasSubstr("no driver is bound at " + (root_ / "bus/i2c/devices/1-0068").string()));
    EXPECT_THAT(text, HasSubstr("multiplexer"));
    EXPECT_THAT(text, HasSubstr("`i2cdetect -y 1`"));
    EXPECT_THAT(text, Not(HasSubstr("unbind")));
    EXPECT_THAT(text, Not(HasSubstr("is bound to")));
    // No node at all (the device was never declared): the same words.
    EXPECT_THAT(kernel_driver_hint(root_.string(), 2, 0x53), HasSubstr("no driver is bound at"));
}

TEST(KernelDriverBusNumber, ComesFromTheDevicePath) {
    EXPECT_EQ(bus_number_of("/dev/i2c-1"), 1);
    EXPECT_EQ(bus_number_of("/dev/i2c-12"), 12);
    EXPECT_EQ(bus_number_of("/dev/null"), std::nullopt);
    EXPECT_EQ(bus_number_of("/dev/i2c-"), std::nullopt);
    EXPECT_EQ(bus_number_of("/dev/i2c-1x"), std::nullopt);
}

}  // namespace
}  // namespace magcald::i2c::test_kernel_driver_hint
