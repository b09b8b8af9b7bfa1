// Runs only under the i2c-sim preload (see CMakeLists.txt): the real LinuxDevice (open, ioctl
// I2C_FUNCS / I2C_SLAVE, libi2c's SMBus calls) and the real HMC5883L driver against the
// emulated /dev/i2c-N. Without the preload the bus does not exist and every test fails.
#include "magcald/chip/hmc5883l/hmc5883l.hpp"
#include "magcald/chip/qmc5883l/qmc5883l.hpp"
#include "magcald/i2c/linux_device.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include <cerrno>
#include <cstdlib>
#include <fstream>

namespace magcald {
namespace {

using chip::Hmc5883l;
using ::testing::HasSubstr;

std::string bus_path() {
    const char* bus = std::getenv("MAGCALD_PRELOAD_TEST_BUS");
    return std::string("/dev/i2c-") + (bus ? bus : "77");
}

void control(const std::string& line) {
    const char* path = std::getenv("MAGCALD_SIM_CONTROL");
    ASSERT_NE(path, nullptr) << "MAGCALD_SIM_CONTROL must be set by the ctest";
    std::ofstream(path, std::ios::app) << line << '\n';
}

class PreloadTest : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        const char* path = std::getenv("MAGCALD_SIM_CONTROL");
        if (path) std::ofstream(path, std::ios::trunc).flush();  // before the sim opens it
    }
};

TEST_F(PreloadTest, TheDriverProbesConfiguresAndReadsThroughLibi2c) {
    i2c::LinuxDevice bus(bus_path(), Hmc5883l::kAddress);
    EXPECT_EQ(bus.description(), bus_path() + " address 0x1e");
    Hmc5883l chip = Hmc5883l::open(bus);
    chip.configure({});
    const auto reading = chip.read();
    EXPECT_TRUE(reading.discarded_stale);
    ASSERT_FALSE(reading.saturated);
    const double field_ut = reading.counts.norm() * 100.0 / 1090.0;
    EXPECT_GT(field_ut, 25.0);  // 50 uT through a random imperfect sensor
    EXPECT_LT(field_ut, 85.0);
}

TEST_F(PreloadTest, SelfTestPassesOverTheEmulatedBus) {
    i2c::LinuxDevice bus(bus_path(), Hmc5883l::kAddress);
    Hmc5883l chip = Hmc5883l::open(bus);
    chip.configure({});
    const auto result = chip.self_test();
    EXPECT_TRUE(result.passed) << result.summary;
}

TEST_F(PreloadTest, InjectedErrnoTravelsThroughIoctlAndLibi2cIntoTheMessage) {
    i2c::LinuxDevice bus(bus_path(), Hmc5883l::kAddress);
    control("fault eio 1");
    std::array<std::uint8_t, 6> data{};
    try {
        bus.read_registers(0x03, data);
        FAIL() << "the injected fault did not arrive";
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EIO);
        EXPECT_EQ(std::string(error.what()), "reading 6 registers from 0x03 on " + bus_path() +
                                                 " address 0x1e failed: Input/output error (errno 5)");
    }
    bus.read_registers(0x03, data);  // one fault only
}

TEST_F(PreloadTest, AnAddressNobodyAnswersAtIsARemoteIoErrorWithTheQmcHint) {
    i2c::LinuxDevice bus(bus_path(), 0x0D);
    try {
        Hmc5883l::probe(bus);
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
        EXPECT_THAT(error.what(), HasSubstr("address 0x0d failed: Remote I/O error (errno 121)"));
        EXPECT_THAT(error.what(), HasSubstr("QMC5883L"));
    }
}

// read_stream is one I2C_RDWR ioctl (a 1-byte pointer write, then the read): the emulation
// serves it from the same simulated chip as the SMBus block read of the same registers.
TEST_F(PreloadTest, ACombinedReadGoesThroughI2cRdwrToTheSameChip) {
    i2c::LinuxDevice bus(bus_path(), Hmc5883l::kAddress);
    std::array<std::uint8_t, 3> stream{};
    bus.read_stream(0x0A, stream);  // identification A B C
    EXPECT_EQ(stream, (std::array<std::uint8_t, 3>{'H', '4', '3'}));
    std::array<std::uint8_t, 3> block{};
    bus.read_registers(0x0A, block);
    EXPECT_EQ(stream, block);
}

TEST_F(PreloadTest, ACombinedReadToAnAddressNobodyAnswersAtNamesTheTransactionAndErrno) {
    i2c::LinuxDevice bus(bus_path(), 0x0D);
    std::array<std::uint8_t, 4> data{};
    try {
        bus.read_stream(0x00, data);
        FAIL() << "nobody answers at 0x0d";
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
        EXPECT_EQ(std::string(error.what()), "reading 4 bytes from register 0x00 in one I2C_RDWR transaction on " +
                                                 bus_path() + " address 0x0d failed: Remote I/O error (errno 121)");
    }
}

TEST_F(PreloadTest, AWrongChipIsReportedByTheProbe) {
    i2c::LinuxDevice bus(bus_path(), Hmc5883l::kAddress);
    control("id 58 59 5a");
    EXPECT_FALSE(Hmc5883l::probe(bus).has_value());
    EXPECT_THAT(Hmc5883l::probe_error(bus), HasSubstr("read 58 59 5a"));
    control("id 48 34 33");
    EXPECT_TRUE(Hmc5883l::probe(bus).has_value());
}

// A board swap: the HMC5883L's address stops answering and a QMC5883L answers at 0x0d, through
// the real Linux backend.
TEST_F(PreloadTest, ABoardSwapMovesTheChipToItsAddress) {
    i2c::LinuxDevice hmc(bus_path(), Hmc5883l::kAddress);
    i2c::LinuxDevice qmc(bus_path(), chip::Qmc5883l::kAddress);
    control("chip qmc5883l");
    EXPECT_THROW(Hmc5883l::probe(hmc), i2c::BusError);
    // The new chip NACKs for its power-on time (350 us): wait for it to answer.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    bool answered = false;
    while (!answered && std::chrono::steady_clock::now() < deadline) {
        try {
            answered = chip::Qmc5883l::probe(qmc).has_value();
        } catch (const i2c::BusError& error) {
            ASSERT_EQ(error.error_number(), EREMOTEIO) << error.what();
        }
    }
    EXPECT_TRUE(answered);
    control("chip hmc5883l");
    EXPECT_TRUE(Hmc5883l::probe(hmc).has_value());
    EXPECT_THROW(chip::Qmc5883l::probe(qmc), i2c::BusError);
}

// MAGCALD_SIM_BOARD=gy87 (its own ctest): the MPU6050 answers at 0x68 and the HMC5883L at 0x1e
// only once the MPU is awake with its bypass on and its I2C master off, all through the real
// Linux backend's SMBus calls.
TEST(PreloadGy87, TheMagnetometerAppearsBehindTheMpusBypass) {
    i2c::LinuxDevice mpu(bus_path(), 0x68);
    i2c::LinuxDevice hmc(bus_path(), Hmc5883l::kAddress);
    std::array<std::uint8_t, 1> who{};
    mpu.read_registers(0x75, who);
    EXPECT_EQ(who[0], 0x68) << "WHO_AM_I";
    try {
        Hmc5883l::probe(hmc);
        FAIL() << "0x1e answered with the bypass closed";
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
    }
    mpu.write_register(0x6B, 0x01);  // awake, gyro clock
    mpu.write_register(0x6A, 0x00);  // I2C_MST_EN off
    mpu.write_register(0x37, 0x02);  // I2C_BYPASS_EN
    EXPECT_TRUE(Hmc5883l::probe(hmc).has_value());

    // The accelerometer of a level board at rest: about +1 g up (16384 LSB/g), through the
    // demo's random errors (offset <= 80 mg, cross-axis 2 %, scale 3 %, misalignment 2 deg).
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    std::array<std::uint8_t, 6> data{};
    mpu.read_registers(0x3B, data);
    auto g = [&](std::size_t i) { return static_cast<std::int16_t>((data[i] << 8) | data[i + 1]) / 16384.0; };
    EXPECT_NEAR(g(0), 0.0, 0.15) << "x";
    EXPECT_NEAR(g(2), 0.0, 0.15) << "y";
    EXPECT_NEAR(g(4), 1.0, 0.15) << "z";

    // More than the SMBus block's 32 bytes in one combined read: the MPU's pointer runs on over
    // SELF_TEST_X (0x0d) .. I2C_SLV4 (0x34), which keep what they hold (no data registers).
    mpu.write_register(0x19, 0x2A);  // SMPLRT_DIV, a mark to find
    std::array<std::uint8_t, 40> stream{};
    mpu.read_stream(0x0D, stream);
    EXPECT_EQ(stream[0x19 - 0x0D], 0x2A);
    std::array<std::uint8_t, 40> blocks{};
    mpu.read_registers(0x0D, std::span(blocks).first(20));
    mpu.read_registers(0x0D + 20, std::span(blocks).last(20));
    EXPECT_EQ(stream, blocks);

    mpu.write_register(0x6B, 0x80);  // DEVICE_RESET closes the bypass again
    EXPECT_THROW(Hmc5883l::probe(hmc), i2c::BusError);
}

}  // namespace
}  // namespace magcald
