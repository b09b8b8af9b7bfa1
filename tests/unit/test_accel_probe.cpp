// Which (chip, address) pairs an accelerometer choice probes, and probe_accelerometer's
// answers: the driver for the chip found, nullptr with the words, or the bus error.
#include "magcald/chip/accelerometer.hpp"
#include "mocks/mock_i2c_device.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <utility>
#include <vector>

namespace magcald::chip::test_accel_probe {
namespace {

using ::testing::AnyNumber;
using ::testing::HasSubstr;
using ::testing::Return;
using ::testing::StrictMock;
using ::testing::Throw;
using magcald::testing::FillRegisters;
using magcald::testing::MockI2cDevice;
using magcald::testing::SpanOfSize;
using AccelOrder = std::vector<std::pair<AccelModel, std::uint8_t>>;

constexpr AccelModel kMpu = AccelModel::Mpu6050, kAdxl = AccelModel::Adxl345;

TEST(AccelProbeOrder, AutoTriesTheMpuAddressesThenTheAdxls) {
    EXPECT_EQ(accel_probe_order({}), (AccelOrder{{kMpu, 0x68}, {kMpu, 0x69}, {kAdxl, 0x53}, {kAdxl, 0x1D}}));
}

TEST(AccelProbeOrder, NoneProbesNothing) {
    EXPECT_TRUE(accel_probe_order({.mode = AccelChoice::Mode::None, .model = {}, .address = {}}).empty());
    EXPECT_TRUE(accel_probe_order({.mode = AccelChoice::Mode::None, .model = kMpu, .address = 0x68}).empty());
}

TEST(AccelProbeOrder, AFixedChipProbesOnlyItsOwnAddresses) {
    EXPECT_EQ(accel_probe_order({.mode = AccelChoice::Mode::Fixed, .model = kAdxl, .address = {}}),
              (AccelOrder{{kAdxl, 0x53}, {kAdxl, 0x1D}}));
    EXPECT_EQ(accel_probe_order({.mode = AccelChoice::Mode::Fixed, .model = kMpu, .address = {}}),
              (AccelOrder{{kMpu, 0x68}, {kMpu, 0x69}}));
    // An MPU9250 is probed as the MPU6050 family: WHO_AM_I tells which one answers.
    EXPECT_EQ(accel_probe_order({.mode = AccelChoice::Mode::Fixed, .model = AccelModel::Mpu9250, .address = {}}),
              (AccelOrder{{kMpu, 0x68}, {kMpu, 0x69}}));
}

TEST(AccelProbeOrder, AGivenAddressIsTheOnlyOneTried) {
    EXPECT_EQ(accel_probe_order({.mode = AccelChoice::Mode::Fixed, .model = kMpu, .address = 0x69}),
              (AccelOrder{{kMpu, 0x69}}));
    EXPECT_EQ(accel_probe_order({.mode = AccelChoice::Mode::Fixed, .model = kAdxl, .address = 0x1D}),
              (AccelOrder{{kAdxl, 0x1D}}));
}

class AccelProbeTest : public ::testing::Test {
protected:
    AccelProbeTest() {
        ON_CALL(bus, description()).WillByDefault(Return(std::string("mock bus address 0x69")));
        EXPECT_CALL(bus, description()).Times(AnyNumber());
    }
    StrictMock<MockI2cDevice> bus;
};

TEST_F(AccelProbeTest, AnMpu9250AnswersTheMpuFamilyAndKeepsItsModelAndAddress) {
    EXPECT_CALL(bus, read_registers(0x75, SpanOfSize(1))).WillOnce(FillRegisters({0x71}));
    std::string why_not = "untouched";
    const auto chip = probe_accelerometer(kMpu, bus, 0x69, &why_not);
    ASSERT_NE(chip, nullptr);
    EXPECT_EQ(chip->model(), AccelModel::Mpu9250);
    EXPECT_EQ(chip->address(), 0x69);
    EXPECT_EQ(&chip->device(), &bus);
    EXPECT_FALSE(chip->configured());
}

TEST_F(AccelProbeTest, AnAdxlAnswersWithItsDriver) {
    EXPECT_CALL(bus, read_registers(0x00, SpanOfSize(1))).WillOnce(FillRegisters({0xE5}));
    const auto chip = probe_accelerometer(kAdxl, bus, 0x53, nullptr);
    ASSERT_NE(chip, nullptr);
    EXPECT_EQ(chip->model(), AccelModel::Adxl345);
    EXPECT_EQ(chip->address(), 0x53);
}

TEST_F(AccelProbeTest, SomethingElseIsNullptrWithTheWords) {
    EXPECT_CALL(bus, read_registers(0x00, SpanOfSize(1))).Times(2).WillRepeatedly(FillRegisters({0x00}));
    std::string why_not;
    EXPECT_EQ(probe_accelerometer(kAdxl, bus, 0x53, &why_not), nullptr);
    EXPECT_THAT(why_not, HasSubstr("DEVID (0x00) reads 0x00, expected 0xe5"));
    EXPECT_CALL(bus, read_registers(0x75, SpanOfSize(1))).Times(2).WillRepeatedly(FillRegisters({0x19}));
    EXPECT_EQ(probe_accelerometer(kMpu, bus, 0x68, &why_not), nullptr);
    EXPECT_THAT(why_not, HasSubstr("WHO_AM_I (0x75) reads 0x19"));
}

TEST_F(AccelProbeTest, ANackPropagatesAsABusError) {
    EXPECT_CALL(bus, read_registers(0x75, SpanOfSize(1)))
        .WillOnce(Throw(i2c::BusError("no ack (errno 121)", EREMOTEIO)));
    try {
        probe_accelerometer(kMpu, bus, 0x68, nullptr);
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
    }
}

}  // namespace
}  // namespace magcald::chip::test_accel_probe

#include "magcald/chip/accel_sensor.hpp"

namespace magcald::chip {
namespace {

TEST(AccelChoiceWords, NameTheChipAndTheAddressOnlyWhenOneIsGiven) {
    const AccelChoice fixed{AccelChoice::Mode::Fixed, AccelModel::Mpu6050, std::nullopt};
    EXPECT_EQ(describe_accel_choice(fixed), "MPU6050");
    AccelChoice at = fixed;
    at.address = 0x69;
    EXPECT_EQ(describe_accel_choice(at), "MPU6050 at 0x69");
    EXPECT_EQ(describe_accel_choice(AccelChoice{AccelChoice::Mode::Auto, std::nullopt, 0x53}), "auto at 0x53");
    EXPECT_EQ(describe_accel_choice(AccelChoice{AccelChoice::Mode::None, std::nullopt, std::nullopt}), "none");
}

// Nothing at any address: no sensor, and the search says what each address did (the words a
// user reads when no accelerometer is found); without a search to fill, the same answer.
TEST(AccelSensorFind, ABusWithNoAccelerometerSaysWhatEachAddressDid) {
    const DeviceOpener nothing = [](std::uint8_t) -> std::unique_ptr<i2c::Device> {
        throw i2c::BusError("no ack (errno 121)", EREMOTEIO);
    };
    AccelSearch search;
    EXPECT_FALSE(AccelSensor::find(nothing, AccelChoice{}, &search));
    EXPECT_EQ(search.tried, "0x68: nothing answered; 0x69: nothing answered; 0x53: nothing answered; "
                            "0x1d: nothing answered");
    EXPECT_TRUE(search.all_silent);
    EXPECT_FALSE(AccelSensor::find(nothing, AccelChoice{}, nullptr));
}

// A device that answers, but not as an accelerometer: the bus is not silent (the daemon then
// says so rather than "no accelerometer on the bus"), and the words name what it read.
TEST(AccelSensorFind, SomethingAnsweringThatIsNoAccelerometerMeansTheBusIsNotSilent) {
    const DeviceOpener one_stranger = [](std::uint8_t address) -> std::unique_ptr<i2c::Device> {
        if (address != 0x69) throw i2c::BusError("no ack (errno 121)", EREMOTEIO);
        auto device = std::make_unique<::testing::NiceMock<magcald::testing::MockI2cDevice>>();
        ON_CALL(*device, read_registers(::testing::_, ::testing::_))
            .WillByDefault(magcald::testing::FillRegisters({0x19}));
        return device;
    };
    AccelSearch search;
    EXPECT_FALSE(AccelSensor::find(one_stranger, AccelChoice{}, &search));
    EXPECT_FALSE(search.all_silent);
    EXPECT_THAT(search.tried, ::testing::StartsWith("0x68: nothing answered; 0x69: "));
    EXPECT_THAT(search.tried, ::testing::HasSubstr("WHO_AM_I (0x75) reads 0x19"));
}

// A bus error other than silence (here EIO) is told as it is and is not silence either.
TEST(AccelSensorFind, ABusErrorThatIsNotSilenceIsToldAsItIs) {
    const DeviceOpener failing = [](std::uint8_t address) -> std::unique_ptr<i2c::Device> {
        if (address == 0x53) throw i2c::BusError("bus stuck (errno 5)", EIO);
        throw i2c::BusError("no ack (errno 121)", EREMOTEIO);
    };
    AccelSearch search;
    EXPECT_FALSE(AccelSensor::find(failing, AccelChoice{}, &search));
    EXPECT_FALSE(search.all_silent);
    EXPECT_THAT(search.tried, ::testing::HasSubstr("0x53: bus stuck (errno 5); 0x1d: nothing answered"));
}

// The MPU's bypass: nothing at its addresses (no acknowledgement, no device) is no bypass and
// no complaint; another bus error keeps it shut and says so, naming the address.
TEST(MpuBypassSearch, NoMpuIsNoBypassAndABusErrorIsSaid) {
    for (const int silence : {EREMOTEIO, ENXIO, ENODEV, ENOENT}) {
        const DeviceOpener nothing = [silence](std::uint8_t) -> std::unique_ptr<i2c::Device> {
            throw i2c::BusError("nothing", silence);
        };
        EXPECT_EQ(open_mpu_bypass(nothing, AccelChoice{}), "") << "errno " << silence;
    }
    const DeviceOpener stuck = [](std::uint8_t) -> std::unique_ptr<i2c::Device> {
        throw i2c::BusError("bus stuck (errno 5)", EIO);
    };
    EXPECT_EQ(open_mpu_bypass(stuck, AccelChoice{}), "cannot open the I2C bypass of the MPU at 0x68: bus stuck (errno 5)");
}

// Where the bypass is looked for: at a configured address only when it can name an MPU; with
// Chip=none or an ADXL345 configured, at the MPU's own two addresses (a GY-87 used as a plain
// compass, its address setting meant for another chip).
TEST(MpuBypassSearch, AConfiguredAddressIsTriedOnlyWhenItCanNameAnMpu) {
    const auto addresses_tried = [](const AccelChoice& choice) {
        std::vector<int> tried;
        const DeviceOpener silent = [&tried](std::uint8_t address) -> std::unique_ptr<i2c::Device> {
            tried.push_back(address);
            throw i2c::BusError("no ack (errno 121)", EREMOTEIO);
        };
        EXPECT_EQ(open_mpu_bypass(silent, choice), "");
        return tried;
    };
    using Mode = AccelChoice::Mode;
    EXPECT_EQ(addresses_tried({.mode = Mode::Fixed, .model = AccelModel::Mpu6050, .address = 0x69}), (std::vector<int>{0x69}));
    EXPECT_EQ(addresses_tried({.mode = Mode::Auto, .model = {}, .address = 0x69}), (std::vector<int>{0x69}));
    EXPECT_EQ(addresses_tried({.mode = Mode::None, .model = AccelModel::Mpu6050, .address = 0x69}), (std::vector<int>{0x68, 0x69}));
    EXPECT_EQ(addresses_tried({.mode = Mode::Fixed, .model = AccelModel::Adxl345, .address = 0x53}), (std::vector<int>{0x68, 0x69}));
}

}  // namespace
}  // namespace magcald::chip
