// The MPU6050 family's gyroscope, temperature and FIFO: exact register traffic against the
// GoogleMock bus (configure_gyroscope's writes, the FIFO_COUNT read and the ONE read_stream of
// whole frames at FIFO_R_W, the reset on an overflow or a misaligned count, the read-back
// check) and the pure tables and decoding (fusion.md section 1).
#include "magcald/chip/accelerometer.hpp"
#include "magcald/chip/mpu6050/mpu6050.hpp"
#include "magcald/chip/mpu6050/mpu6050_accelerometer.hpp"
#include "mocks/mock_i2c_device.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

// A namespace of its own: the register names below are the MPU's.
namespace magcald::chip::test_mpu6050_gyro {
namespace {

using ::testing::_;
using ::testing::AnyNumber;
using ::testing::HasSubstr;
using ::testing::InSequence;
using ::testing::Return;
using ::testing::StrictMock;
using magcald::testing::FillRegisters;
using magcald::testing::MockI2cDevice;
using magcald::testing::SpanOfSize;
using std::chrono::microseconds;
using GyroRange = Mpu6050::GyroRange;

constexpr std::uint8_t kSmplrtDiv = 0x19, kConfig = 0x1A, kGyroConfig = 0x1B, kAccelConfig = 0x1C,
                       kAccelConfig2 = 0x1D, kFifoEn = 0x23, kAccelXout = 0x3B, kTempOut = 0x41, kUserCtrl = 0x6A,
                       kPwrMgmt1 = 0x6B, kFifoCount = 0x72, kFifoRw = 0x74, kWhoAmI = 0x75;

void push_be(std::vector<std::uint8_t>& bytes, int value) {
    const auto u = static_cast<std::uint16_t>(static_cast<std::int16_t>(value));
    bytes.push_back(static_cast<std::uint8_t>(u >> 8));
    bytes.push_back(static_cast<std::uint8_t>(u & 0xff));
}

// One FIFO frame as the chip writes it: accel X Y Z, temperature, gyro X Y Z, big-endian.
std::vector<std::uint8_t> frame_bytes(std::array<int, 3> accel, int temperature, std::array<int, 3> gyro) {
    std::vector<std::uint8_t> bytes;
    for (int v : accel) push_be(bytes, v);
    push_be(bytes, temperature);
    for (int v : gyro) push_be(bytes, v);
    return bytes;
}

// `n` frames, the k-th with accel X = 100 k and gyro Z = -10 k, so order shows.
std::vector<std::uint8_t> numbered_frames(int n) {
    std::vector<std::uint8_t> bytes;
    for (int k = 0; k < n; ++k) {
        const std::vector<std::uint8_t> one = frame_bytes({100 * k, 0, 16384}, 0, {0, 0, -10 * k});
        bytes.insert(bytes.end(), one.begin(), one.end());
    }
    return bytes;
}

std::vector<std::uint8_t> count_bytes(int count) {
    std::vector<std::uint8_t> bytes;
    push_be(bytes, count);
    return bytes;
}

class Mpu6050GyroTest : public ::testing::Test {
protected:
    Mpu6050GyroTest() { allow_description(); }

    void allow_description() {
        ON_CALL(bus, description()).WillByDefault(Return(std::string("mock bus address 0x68")));
        EXPECT_CALL(bus, description()).Times(AnyNumber());
    }
    void expect_read(std::uint8_t reg, std::vector<std::uint8_t> bytes) {
        EXPECT_CALL(bus, read_registers(reg, SpanOfSize(bytes.size()))).WillOnce(FillRegisters(bytes));
    }
    void expect_write(std::uint8_t reg, std::uint8_t value) { EXPECT_CALL(bus, write_register(reg, value)); }
    void expect_fifo_reset() {
        expect_write(kFifoEn, 0x00);    // nothing collected while it empties
        expect_write(kUserCtrl, 0x04);  // FIFO_RESET, FIFO off, I2C_MST_EN 0
        expect_write(kFifoEn, 0xF8);    // TEMP XG YG ZG ACCEL
        expect_write(kUserCtrl, 0x40);  // FIFO_EN, I2C_MST_EN 0
    }
    // The whole configuration with the gyro (inside an InSequence).
    void expect_configure(std::uint8_t config, std::uint8_t divider, std::uint8_t accel_config,
                          std::uint8_t gyro_config, bool config2 = false) {
        expect_write(kPwrMgmt1, 0x01);
        expect_write(kConfig, config);
        expect_write(kSmplrtDiv, divider);
        expect_write(kAccelConfig, accel_config);
        if (config2) expect_write(kAccelConfig2, config);
        expect_write(kGyroConfig, gyro_config);
        expect_fifo_reset();
    }
    void settle() {
        ::testing::Mock::VerifyAndClearExpectations(&bus);
        allow_description();
    }

    Mpu6050Accelerometer probed(std::uint8_t who_am_i = 0x68) {
        EXPECT_CALL(bus, read_registers(kWhoAmI, SpanOfSize(1))).WillOnce(FillRegisters({who_am_i}));
        auto chip = Mpu6050::probe(bus, [](microseconds) {});
        if (!chip) throw std::logic_error("probe failed in the fixture");
        settle();
        return Mpu6050Accelerometer(std::move(*chip), 0x68);
    }
    // The defaults: +-500 deg/s, 100 Hz (divider 9), the 44 Hz filter, the accelerometer at +-2 g.
    Mpu6050Accelerometer with_gyro(std::uint8_t who_am_i = 0x68) {
        Mpu6050Accelerometer chip = probed(who_am_i);
        {
            InSequence order;
            expect_configure(0x03, 9, 0x00, 0x08, who_am_i != 0x68);
            chip.configure_gyroscope({});
        }
        settle();
        return chip;
    }

    StrictMock<MockI2cDevice> bus;
};

// --- pure parts ----------------------------------------------------------------------------

TEST(Mpu6050GyroTables, FullScaleSensitivityAndRegisterBytePerFsSel) {
    const std::array<GyroRange, 4> ranges{GyroRange::Dps250, GyroRange::Dps500, GyroRange::Dps1000,
                                          GyroRange::Dps2000};
    const std::array<int, 4> dps{250, 500, 1000, 2000};
    const std::array<double, 4> lsb{131, 65.5, 32.8, 16.4};
    for (std::size_t i = 0; i < ranges.size(); ++i) {
        EXPECT_EQ(Mpu6050::gyro_range_dps(ranges[i]), dps[i]);
        EXPECT_EQ(Mpu6050::gyro_range_from_dps(dps[i]), ranges[i]);
        EXPECT_DOUBLE_EQ(Mpu6050::lsb_per_dps(ranges[i]), lsb[i]);
        EXPECT_EQ(Mpu6050::gyro_config_byte(ranges[i]), i << 3) << "FS_SEL in bits 4:3, the rest clear";
    }
    try {
        Mpu6050::gyro_range_from_dps(300);
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("no +-300 deg/s range: choose 250, 500, 1000 or 2000 deg/s"));
    }
    EXPECT_THROW(Mpu6050::lsb_per_dps(static_cast<GyroRange>(4)), Error);
}

TEST(Mpu6050GyroTables, TheAntiAliasFilterIsTheWidestAtOrBelowHalfTheRate) {
    EXPECT_EQ(Mpu6050::filter_for_rate(100), Mpu6050::Filter::Hz44);
    EXPECT_EQ(Mpu6050::filter_for_rate(200), Mpu6050::Filter::Hz94);
    EXPECT_EQ(Mpu6050::filter_for_rate(50), Mpu6050::Filter::Hz21);
    EXPECT_EQ(Mpu6050::filter_for_rate(87), Mpu6050::Filter::Hz21) << "43.5 Hz: 44 Hz would be above it";
    EXPECT_DOUBLE_EQ(Mpu6050::gyro_filter_hz(Mpu6050::Filter::Hz44, AccelModel::Mpu6050), 42);
    EXPECT_DOUBLE_EQ(Mpu6050::gyro_filter_hz(Mpu6050::Filter::Hz44, AccelModel::Mpu6500), 41);
    EXPECT_THROW(Mpu6050::filter_for_rate(0), Error);
}

TEST(Mpu6050GyroTables, TemperatureFollowsEachFamilysFormula) {
    // MPU6050: raw / 340 + 36.53; the PS's -521 LSB at 35 C.
    EXPECT_NEAR(Mpu6050::temperature_c(-521, AccelModel::Mpu6050), 35.0, 0.01);
    EXPECT_DOUBLE_EQ(Mpu6050::temperature_c(0, AccelModel::Mpu6050), 36.53);
    EXPECT_NEAR(Mpu6050::temperature_c(3400, AccelModel::Mpu6050), 46.53, 1e-9);
    // MPU6500/9250: raw / 333.87 + 21.
    EXPECT_DOUBLE_EQ(Mpu6050::temperature_c(0, AccelModel::Mpu9250), 21);
    EXPECT_NEAR(Mpu6050::temperature_c(-3339, AccelModel::Mpu6500), 11.0, 0.001);
}

TEST(Mpu6050GyroTables, AFrameDecodesAccelTemperatureAndGyroInRegisterOrder) {
    const std::vector<std::uint8_t> bytes = frame_bytes({16384, -8192, 1}, -521, {131, -262, 13});
    const ImuFrame f = Mpu6050::decode_frame(std::span<const std::uint8_t, 14>(bytes.data(), 14), Mpu6050::Range::G2,
                                             GyroRange::Dps250, AccelModel::Mpu6050);
    EXPECT_EQ(f.accel_raw, (std::array<std::int16_t, 3>{16384, -8192, 1}));
    EXPECT_DOUBLE_EQ(f.accel_g.x(), 1.0);
    EXPECT_DOUBLE_EQ(f.accel_g.y(), -0.5);
    EXPECT_NEAR(f.temperature_c, 35.0, 0.01);
    EXPECT_EQ(f.gyro_raw, (std::array<std::int16_t, 3>{131, -262, 13}));
    EXPECT_DOUBLE_EQ(f.gyro_dps.x(), 1.0);
    EXPECT_DOUBLE_EQ(f.gyro_dps.y(), -2.0);
    EXPECT_DOUBLE_EQ(f.gyro_dps.z(), 13.0 / 131);
    EXPECT_FALSE(f.accel_saturated);
    EXPECT_FALSE(f.gyro_saturated);
}

TEST(Mpu6050GyroTables, CountsToDegreesPerSecondPerFsSelAndARailIsSaturatedNaN) {
    const std::vector<std::uint8_t> bytes = frame_bytes({0, 0, 0}, 0, {1000, 32767, -32768});
    const auto frame = std::span<const std::uint8_t, 14>(bytes.data(), 14);
    for (GyroRange range : {GyroRange::Dps250, GyroRange::Dps500, GyroRange::Dps1000, GyroRange::Dps2000}) {
        const ImuFrame f = Mpu6050::decode_frame(frame, Mpu6050::Range::G2, range, AccelModel::Mpu6050);
        EXPECT_DOUBLE_EQ(f.gyro_dps.x(), 1000 / Mpu6050::lsb_per_dps(range));
        EXPECT_TRUE(std::isnan(f.gyro_dps.y()));
        EXPECT_TRUE(std::isnan(f.gyro_dps.z()));
        EXPECT_TRUE(f.gyro_saturated);
        EXPECT_EQ(f.gyro_raw[1], 32767);
    }
    const std::vector<std::uint8_t> inside = frame_bytes({0, 0, -32768}, 0, {32766, -32767, 0});
    const ImuFrame f = Mpu6050::decode_frame(std::span<const std::uint8_t, 14>(inside.data(), 14), Mpu6050::Range::G2,
                                             GyroRange::Dps2000, AccelModel::Mpu6050);
    EXPECT_FALSE(f.gyro_saturated) << "one count inside the rails";
    EXPECT_DOUBLE_EQ(f.gyro_dps.y(), -32767 / 16.4);
    EXPECT_TRUE(f.accel_saturated);
    EXPECT_TRUE(std::isnan(f.accel_g.z()));
}

TEST(Mpu6050GyroTables, TheFifoCountSaysWhatToReadOrThatTheFifoMustBeEmptied) {
    const auto plan = [](int count, AccelModel model = AccelModel::Mpu6050) {
        return Mpu6050::plan_fifo_read(static_cast<std::uint16_t>(count), model);
    };
    EXPECT_EQ(plan(0).frames_to_read, 0u);
    EXPECT_FALSE(plan(0).reset());
    EXPECT_EQ(plan(28).frames_to_read, 2u);
    EXPECT_EQ(plan(28).frames_waiting, 0);
    EXPECT_EQ(plan(20 * 14).frames_to_read, 16u) << "at most one batch";
    EXPECT_EQ(plan(20 * 14).frames_waiting, 4);
    EXPECT_EQ(plan(72 * 14).frames_waiting, 56);
    EXPECT_FALSE(plan(72 * 14).reset()) << "1008 bytes: room for one more frame";

    // 73 frames (1022 bytes) leave no room for the next; 1024 already lost bytes.
    for (int count : {73 * 14, 1023, 1024}) {
        const Mpu6050::FifoPlan full = plan(count);
        EXPECT_TRUE(full.overflowed) << count;
        EXPECT_EQ(full.frames_lost, 73) << count;
        EXPECT_EQ(full.frames_to_read, 0u) << count;
    }
    // The MPU6500/9250's FIFO is 512 bytes: 36 frames (504) fill it.
    EXPECT_TRUE(plan(512, AccelModel::Mpu6500).overflowed);
    EXPECT_TRUE(plan(504, AccelModel::Mpu9250).overflowed);
    EXPECT_EQ(plan(504, AccelModel::Mpu9250).frames_lost, 36);
    EXPECT_FALSE(plan(490, AccelModel::Mpu6500).reset());
    EXPECT_FALSE(plan(504, AccelModel::Mpu6050).reset()) << "504 bytes is a third of the MPU6050's";

    const Mpu6050::FifoPlan odd = plan(29);
    EXPECT_TRUE(odd.misaligned);
    EXPECT_FALSE(odd.overflowed);
    EXPECT_EQ(odd.frames_lost, 2);
    EXPECT_EQ(odd.frames_to_read, 0u);
}

// --- configure -----------------------------------------------------------------------------

TEST_F(Mpu6050GyroTest, ConfigureGyroscopeWritesRangeRateFilterThenStartsTheFifoEmpty) {
    Mpu6050Accelerometer chip = probed();
    EXPECT_FALSE(chip.gyroscope_configured());
    InSequence order;
    // 100 Hz: divider 9, the 44 Hz filter (gyro 42 Hz); +-500 deg/s: FS_SEL 1. USER_CTRL is
    // written whole, never with I2C_MST_EN (0x20): the bypass stays usable. No DEVICE_RESET.
    expect_configure(0x03, 9, 0x00, 0x08);
    const Schedule schedule = chip.configure_gyroscope({});
    EXPECT_TRUE(chip.gyroscope_configured());
    EXPECT_TRUE(chip.configured());
    EXPECT_EQ(schedule.period, microseconds(10'000));
    EXPECT_EQ(schedule.first_data, microseconds(30'000 + 19'600 + 10'000));  // wake, 4 x 4.9 ms, a sample
    EXPECT_EQ(chip.describe_gyroscope(), "+-500 deg/s, 42 Hz low-pass, 100 Hz FIFO");
    EXPECT_EQ(chip.describe_settings(), "+-2 g, 44 Hz low-pass, 100 Hz");
}

TEST_F(Mpu6050GyroTest, OnAnMpu6500TheAccelerometersFilterRegisterFollowsAndTheRangeAndRateAreTheAskedOnes) {
    Mpu6050Accelerometer chip = probed(0x70);
    InSequence order;
    expect_configure(0x02, 4, 0x00, 0x18, true);  // 200 Hz: divider 4, the 94 Hz filter; +-2000 deg/s
    chip.configure_gyroscope({.range_dps = 2000, .sample_rate_hz = 200, .filter_hz = {}});
    EXPECT_EQ(chip.describe_gyroscope(), "+-2000 deg/s, 92 Hz low-pass, 200 Hz FIFO");
}

TEST_F(Mpu6050GyroTest, AnAskedFilterWinsAndTheAccelerometersRangeIsKept) {
    Mpu6050Accelerometer chip = probed();
    InSequence order;
    EXPECT_CALL(bus, write_register(_, _)).Times(4);  // the accelerometer alone first
    chip.configure({.range_g = 8, .filter_hz = {}, .sample_rate_hz = 15});
    expect_configure(0x05, 19, 0x10, 0x00);  // 10 Hz filter asked, 50 Hz, +-8 g kept, +-250 deg/s
    chip.configure_gyroscope({.range_dps = 250, .sample_rate_hz = 50, .filter_hz = 10});
}

TEST_F(Mpu6050GyroTest, AnAccelerometerConfigureAfterwardsKeepsTheGyroscopeAndItsRate) {
    Mpu6050Accelerometer chip = with_gyro();
    InSequence order;
    expect_configure(0x03, 9, 0x08, 0x08);  // +-4 g now; 100 Hz, the gyro and its FIFO stay
    chip.configure({.range_g = 4, .filter_hz = {}, .sample_rate_hz = 15});
    EXPECT_TRUE(chip.gyroscope_configured());
}

TEST_F(Mpu6050GyroTest, BadGyroSettingsAreRefusedWithTheAllowedValuesAndNoBusTraffic) {
    Mpu6050Accelerometer chip = probed();  // StrictMock: any bus call fails the test
    for (double rate : {49.0, 201.0, 0.0, std::nan("")}) {
        try {
            chip.configure_gyroscope({.range_dps = 500, .sample_rate_hz = rate, .filter_hz = {}});
            FAIL() << rate;
        } catch (const Error& error) {
            EXPECT_THAT(error.what(), HasSubstr("choose 50 to 200 Hz"));
        }
    }
    try {
        chip.validate(GyroSettings{.range_dps = 300, .sample_rate_hz = 100, .filter_hz = {}});
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("choose 250, 500, 1000 or 2000 deg/s"));
    }
    EXPECT_FALSE(chip.gyroscope_configured());
}

TEST_F(Mpu6050GyroTest, AnAccelerometerFasterThanTheGyroscopeIsRefusedTheyShareOneRate) {
    Mpu6050Accelerometer chip = with_gyro();
    try {
        chip.configure({.range_g = 2, .filter_hz = {}, .sample_rate_hz = 400});
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("the accelerometer asks for 400 Hz, more than the gyroscope's 100 Hz"));
    }
}

// --- collect_fifo --------------------------------------------------------------------------

TEST_F(Mpu6050GyroTest, CollectReadsTheCountThenWholeFramesInOneStreamAtFifoRw) {
    Mpu6050Accelerometer chip = with_gyro();
    InSequence order;
    expect_read(kFifoCount, count_bytes(3 * 14));
    EXPECT_CALL(bus, read_stream(kFifoRw, SpanOfSize(3 * 14))).WillOnce(FillRegisters(numbered_frames(3)));
    const FifoBatch batch = chip.collect_fifo();
    ASSERT_EQ(batch.count, 3u);
    EXPECT_FALSE(batch.emptied());
    EXPECT_EQ(batch.frames_lost, 0);
    EXPECT_EQ(batch.frames_waiting, 0);
    EXPECT_DOUBLE_EQ(batch.sample_period_s, 0.01);
    EXPECT_DOUBLE_EQ(batch.accel_lsb_per_g, 16384) << "+-2 g";
    for (int k = 0; k < 3; ++k) {
        const ImuFrame& f = batch.view()[static_cast<std::size_t>(k)];
        EXPECT_DOUBLE_EQ(f.accel_g.x(), 100.0 * k / 16384) << "oldest first";
        EXPECT_DOUBLE_EQ(f.accel_g.z(), 1.0);
        EXPECT_DOUBLE_EQ(f.gyro_dps.z(), -10.0 * k / 65.5) << "+-500 deg/s";
        EXPECT_DOUBLE_EQ(f.temperature_c, 36.53);
    }
}

TEST_F(Mpu6050GyroTest, AnEmptyFifoIsOneCountReadAndNothingElse) {
    Mpu6050Accelerometer chip = with_gyro();
    expect_read(kFifoCount, count_bytes(0));
    const FifoBatch batch = chip.collect_fifo();
    EXPECT_EQ(batch.count, 0u);
    EXPECT_FALSE(batch.emptied());
}

TEST_F(Mpu6050GyroTest, MoreThanOneBatchWaitingIsReadSixteenFramesAtATime) {
    Mpu6050Accelerometer chip = with_gyro();
    InSequence order;
    expect_read(kFifoCount, count_bytes(20 * 14));  // 280 = 0x0118: the high byte matters
    EXPECT_CALL(bus, read_stream(kFifoRw, SpanOfSize(16 * 14))).WillOnce(FillRegisters(numbered_frames(16)));
    const FifoBatch batch = chip.collect_fifo();
    EXPECT_EQ(batch.count, kMaxFifoFrames);
    EXPECT_EQ(batch.frames_waiting, 4);
    EXPECT_DOUBLE_EQ(batch.view().back().accel_g.x(), 1500.0 / 16384);
}

TEST_F(Mpu6050GyroTest, AnOverflowEmptiesTheFifoAndIsReportedNotThrown) {
    Mpu6050Accelerometer chip = with_gyro();
    InSequence order;
    expect_read(kFifoCount, count_bytes(1024));
    expect_fifo_reset();  // and no read at FIFO_R_W (StrictMock): the bytes are out of step
    const FifoBatch batch = chip.collect_fifo();
    EXPECT_TRUE(batch.overflowed);
    EXPECT_FALSE(batch.misaligned);
    EXPECT_EQ(batch.frames_lost, 73);
    EXPECT_EQ(batch.count, 0u);
    // The next tick goes on as usual.
    expect_read(kFifoCount, count_bytes(14));
    EXPECT_CALL(bus, read_stream(kFifoRw, SpanOfSize(14))).WillOnce(FillRegisters(numbered_frames(1)));
    const FifoBatch next = chip.collect_fifo();
    EXPECT_EQ(next.count, 1u);
    EXPECT_FALSE(next.overflowed);
}

TEST_F(Mpu6050GyroTest, TheMpu9250OverflowsAtItsOwnFiveHundredTwelveBytes) {
    Mpu6050Accelerometer chip = with_gyro(0x71);
    InSequence order;
    expect_read(kFifoCount, count_bytes(512));
    expect_fifo_reset();
    const FifoBatch batch = chip.collect_fifo();
    EXPECT_TRUE(batch.overflowed);
    EXPECT_EQ(batch.frames_lost, 36);
}

TEST_F(Mpu6050GyroTest, ACountThatIsNotWholeFramesEmptiesTheFifoAndSaysSo) {
    Mpu6050Accelerometer chip = with_gyro();
    InSequence order;
    expect_read(kFifoCount, count_bytes(2 * 14 + 3));
    expect_fifo_reset();
    const FifoBatch batch = chip.collect_fifo();
    EXPECT_TRUE(batch.misaligned);
    EXPECT_FALSE(batch.overflowed);
    EXPECT_EQ(batch.frames_lost, 2);
    EXPECT_EQ(batch.count, 0u);
}

TEST_F(Mpu6050GyroTest, ABusErrorInTheStreamPropagates) {
    Mpu6050Accelerometer chip = with_gyro();
    InSequence order;
    expect_read(kFifoCount, count_bytes(14));
    EXPECT_CALL(bus, read_stream(kFifoRw, SpanOfSize(14)))
        .WillOnce(::testing::Throw(i2c::BusError("no ack (errno 121)", EREMOTEIO)));
    EXPECT_THROW(chip.collect_fifo(), i2c::BusError);
}

TEST_F(Mpu6050GyroTest, TheFifoAndTheFrameNeedTheGyroscopeConfiguredAndTouchNothingOtherwise) {
    Mpu6050Accelerometer chip = probed();
    try {
        chip.collect_fifo();
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("asked for FIFO data before its gyroscope was configured"));
    }
    EXPECT_CALL(bus, write_register(_, _)).Times(4);
    chip.configure({});  // the accelerometer alone is not enough
    EXPECT_THROW(chip.collect_fifo(), Error);
    EXPECT_THROW(chip.driver().collect_frame(), Error);
}

// --- single reads --------------------------------------------------------------------------

TEST_F(Mpu6050GyroTest, TemperatureIsOneTwoByteReadAtTempOut) {
    Mpu6050Accelerometer chip = probed();
    expect_read(kTempOut, {0xFD, 0xF7});  // -521
    EXPECT_NEAR(chip.read_temperature_c(), 35.0, 0.01);
    Mpu6050Accelerometer mpu6500 = probed(0x70);
    expect_read(kTempOut, count_bytes(3339));
    EXPECT_NEAR(mpu6500.read_temperature_c(), 31.0, 0.001);
}

TEST_F(Mpu6050GyroTest, CollectFrameIsOneFourteenByteBlockFromAccelXout) {
    Mpu6050Accelerometer chip = with_gyro();
    expect_read(kAccelXout, frame_bytes({0, 8192, 16384}, 340, {655, 0, -655}));
    const ImuFrame f = chip.driver().collect_frame();
    EXPECT_DOUBLE_EQ(f.accel_g.y(), 0.5);
    EXPECT_NEAR(f.temperature_c, 37.53, 1e-9);
    EXPECT_DOUBLE_EQ(f.gyro_dps.x(), 10.0);
    EXPECT_DOUBLE_EQ(f.gyro_dps.z(), -10.0);
}

// --- check_configuration -------------------------------------------------------------------

// SMPLRT_DIV..FIFO_EN (0x19..0x23) as configure_gyroscope({}) leaves them, CONFIG with an
// EXT_SYNC bit that is not ours.
std::vector<std::uint8_t> configured_block() { return {9, 0x03 | 0x08, 0x08, 0x00, 0, 0, 0, 0, 0, 0, 0xF8}; }

TEST_F(Mpu6050GyroTest, CheckConfigurationReadsTheBlockToFifoEnAndUserCtrlWithPowerManagement) {
    Mpu6050Accelerometer chip = with_gyro();
    InSequence order;
    expect_read(kSmplrtDiv, configured_block());
    expect_read(kUserCtrl, {0x40, 0x01});
    EXPECT_EQ(chip.check_configuration(), "");
}

TEST_F(Mpu6050GyroTest, AGyroRangeFifoOrMasterBitThatChangedIsNamed) {
    Mpu6050Accelerometer chip = with_gyro();
    InSequence order;
    std::vector<std::uint8_t> block = configured_block();
    block[2] = 0x18;   // GYRO_CONFIG +-2000 deg/s
    block[10] = 0x00;  // FIFO_EN: nothing collected
    expect_read(kSmplrtDiv, block);
    expect_read(kUserCtrl, {0x60, 0x01});  // I2C_MST_EN set
    const std::string text = chip.check_configuration();
    EXPECT_THAT(text, HasSubstr("GYRO_CONFIG reads 0x18 (+-2000 deg/s), configured 0x08"));
    EXPECT_THAT(text, HasSubstr("FIFO_EN reads 0x00, configured 0xf8"));
    EXPECT_THAT(text, HasSubstr("USER_CTRL reads 0x60, configured 0x40 (FIFO_EN set, I2C_MST_EN clear)"));
    EXPECT_THAT(text, ::testing::Not(HasSubstr("SMPLRT_DIV")));
}

TEST_F(Mpu6050GyroTest, AfterAResetTheFifoIsOffAndTheChipAsleep) {
    Mpu6050Accelerometer chip = with_gyro();
    InSequence order;
    expect_read(kSmplrtDiv, std::vector<std::uint8_t>(11, 0));
    expect_read(kUserCtrl, {0x00, 0x40});
    const std::string text = chip.check_configuration();
    EXPECT_THAT(text, HasSubstr("PWR_MGMT_1 reads 0x40 (asleep)"));
    EXPECT_THAT(text, HasSubstr("USER_CTRL reads 0x00"));
    EXPECT_THAT(text, HasSubstr("the chip was reset"));
}

// --- the capability ------------------------------------------------------------------------

TEST_F(Mpu6050GyroTest, AnMpuHasAGyroscopeAndAnAdxl345None) {
    EXPECT_CALL(bus, read_registers(kWhoAmI, SpanOfSize(1))).WillOnce(FillRegisters({0x68}));
    const std::unique_ptr<Accelerometer> mpu = probe_accelerometer(AccelModel::Mpu6050, bus, 0x68, nullptr);
    ASSERT_NE(mpu, nullptr);
    EXPECT_NE(mpu->imu(), nullptr);
    EXPECT_CALL(bus, read_registers(0x00, SpanOfSize(1))).WillOnce(FillRegisters({0xE5}));  // DEVID
    const std::unique_ptr<Accelerometer> adxl = probe_accelerometer(AccelModel::Adxl345, bus, 0x53, nullptr);
    ASSERT_NE(adxl, nullptr);
    EXPECT_EQ(adxl->imu(), nullptr);
}

}  // namespace
}  // namespace magcald::chip::test_mpu6050_gyro
