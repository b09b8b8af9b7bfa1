// The MPU6050 family driver: exact register traffic against the GoogleMock bus (probe, configure,
// collect, the read-back check, the self-test and its restore, the bypass) and the pure decoding.
#include "magcald/chip/mpu6050/mpu6050.hpp"
#include "magcald/chip/mpu6050/mpu6050_accelerometer.hpp"
#include "mocks/mock_i2c_device.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <vector>

// A namespace of its own: the register names below are the MPU's.
namespace magcald::chip::test_mpu6050 {
namespace {

using ::testing::_;
using ::testing::AnyNumber;
using ::testing::HasSubstr;
using ::testing::InSequence;
using ::testing::Return;
using ::testing::StrictMock;
using ::testing::Throw;
using magcald::testing::FillRegisters;
using magcald::testing::MockI2cDevice;
using magcald::testing::SpanOfSize;
using std::chrono::microseconds;

constexpr std::uint8_t kSelfTestX = 0x0D, kSmplrtDiv = 0x19, kConfig = 0x1A, kAccelConfig = 0x1C, kAccelConfig2 = 0x1D,
                       kIntPinCfg = 0x37, kAccelXout = 0x3B, kUserCtrl = 0x6A, kPwrMgmt1 = 0x6B, kWhoAmI = 0x75;

// X Y Z big-endian, as the chip sends them from 0x3B.
std::vector<std::uint8_t> mpu_block(int x, int y, int z) {
    std::vector<std::uint8_t> bytes;
    for (int v : {x, y, z}) {
        const auto u = static_cast<std::uint16_t>(static_cast<std::int16_t>(v));
        bytes.push_back(static_cast<std::uint8_t>(u >> 8));
        bytes.push_back(static_cast<std::uint8_t>(u & 0xff));
    }
    return bytes;
}

class Mpu6050Test : public ::testing::Test {
protected:
    Mpu6050Test() {
        ON_CALL(bus, description()).WillByDefault(Return(std::string("mock bus address 0x68")));
        EXPECT_CALL(bus, description()).Times(AnyNumber());
    }

    void expect_who_am_i(std::uint8_t value) {
        EXPECT_CALL(bus, read_registers(kWhoAmI, SpanOfSize(1))).WillOnce(FillRegisters({value}));
    }
    void expect_read(std::uint8_t reg, std::vector<std::uint8_t> bytes) {
        EXPECT_CALL(bus, read_registers(reg, SpanOfSize(bytes.size()))).WillOnce(FillRegisters(bytes));
    }
    void expect_write(std::uint8_t reg, std::uint8_t value) { EXPECT_CALL(bus, write_register(reg, value)); }
    // configure()'s four writes (inside an InSequence).
    void expect_configure(std::uint8_t config, std::uint8_t divider, std::uint8_t accel_config) {
        expect_write(kPwrMgmt1, 0x01);
        expect_write(kConfig, config);
        expect_write(kSmplrtDiv, divider);
        expect_write(kAccelConfig, accel_config);
    }

    Mpu6050Accelerometer probed(std::uint8_t who_am_i = 0x68) {
        expect_who_am_i(who_am_i);
        auto chip = Mpu6050::probe(bus, [this](microseconds d) { sleeps.push_back(d); });
        if (!chip) throw std::logic_error("probe failed in the fixture");
        ::testing::Mock::VerifyAndClearExpectations(&bus);
        EXPECT_CALL(bus, description()).Times(AnyNumber());
        return Mpu6050Accelerometer(std::move(*chip), 0x68);
    }
    // Defaults: +-2 g, 21 Hz (DLPF_CFG 4), 15 Hz -> divider 65 (1000 / 66 = 15.2 Hz).
    Mpu6050Accelerometer configured(std::uint8_t who_am_i = 0x68) {
        Mpu6050Accelerometer chip = probed(who_am_i);
        InSequence order;
        expect_configure(0x04, 65, 0x00);
        if (who_am_i != 0x68) expect_write(kAccelConfig2, 0x04);  // the MPU6500/9250's accelerometer filter
        chip.configure({});
        ::testing::Mock::VerifyAndClearExpectations(&bus);
        EXPECT_CALL(bus, description()).Times(AnyNumber());
        sleeps.clear();
        return chip;
    }

    StrictMock<MockI2cDevice> bus;
    std::vector<microseconds> sleeps;
};

// --- probe ---------------------------------------------------------------------------------

TEST_F(Mpu6050Test, ProbeReadsWhoAmIOnlyAndWritesNothing) {
    expect_who_am_i(0x68);
    auto chip = Mpu6050::probe(bus);
    ASSERT_TRUE(chip.has_value());
    EXPECT_EQ(chip->model(), AccelModel::Mpu6050);
    EXPECT_FALSE(chip->configured());
}

TEST_F(Mpu6050Test, TheMpu6500AndMpu9250AreToldApartByWhoAmI) {
    expect_who_am_i(0x70);
    EXPECT_EQ(Mpu6050::probe(bus)->model(), AccelModel::Mpu6500);
    expect_who_am_i(0x71);
    EXPECT_EQ(Mpu6050::probe(bus)->model(), AccelModel::Mpu9250);
}

TEST_F(Mpu6050Test, AWrongWhoAmIIsNotAnMpuAndTheWordsNameTheValueAndWhatWasExpected) {
    expect_who_am_i(0x72);
    EXPECT_FALSE(Mpu6050::probe(bus).has_value());
    expect_who_am_i(0x72);
    const std::string text = Mpu6050::probe_error(bus);
    EXPECT_THAT(text, HasSubstr("no MPU6050 on mock bus address 0x68"));
    EXPECT_THAT(text, HasSubstr("WHO_AM_I (0x75) reads 0x72, expected 0x68 (MPU6050), 0x70 (MPU6500) or 0x71 "
                                "(MPU9250)"));
    EXPECT_THAT(Mpu6050::describe_who_am_i_mismatch("bus", 0xFF), HasSubstr("nothing driving it"));
}

TEST_F(Mpu6050Test, ANackDuringProbeKeepsErrnoAndGainsTheAddressHint) {
    EXPECT_CALL(bus, read_registers(kWhoAmI, SpanOfSize(1)))
        .WillOnce(Throw(i2c::BusError("reading 1 registers from 0x75 failed: Remote I/O error (errno 121)",
                                      EREMOTEIO)));
    try {
        Mpu6050::probe(bus);
        FAIL() << "probe() swallowed a bus error";
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
        EXPECT_THAT(error.what(), HasSubstr("no device acknowledged"));
        EXPECT_THAT(error.what(), HasSubstr("0x68 (AD0 low) or 0x69"));
    }
}

// --- configure -----------------------------------------------------------------------------

TEST_F(Mpu6050Test, ConfigureWakesWithoutResetThenFilterDividerAndRange) {
    Mpu6050Accelerometer chip = probed();
    InSequence order;
    expect_configure(0x04, 65, 0x00);  // the compass default: 21 Hz, 15.2 Hz, +-2 g
    const Schedule schedule = chip.configure({});
    EXPECT_TRUE(chip.configured());
    EXPECT_EQ(schedule.period, microseconds(66'000));
    EXPECT_EQ(schedule.first_data, microseconds(30'000 + 34'000 + 66'000));  // wake, 4 x 8.5 ms, a period
    EXPECT_EQ(chip.describe_settings(), "+-2 g, 21 Hz low-pass, 15.15 Hz");

    expect_configure(0x03, 9, 0x18);  // 44 Hz, 1000 / 10 = 100 Hz, +-16 g (AFS_SEL 3)
    chip.configure({.range_g = 16, .filter_hz = 44, .sample_rate_hz = 100});
    EXPECT_EQ(chip.describe_settings(), "+-16 g, 44 Hz low-pass, 100 Hz");
}

TEST_F(Mpu6050Test, TheWidestFilterSwitchesTheDividerToTheEightKilohertzGyroRate) {
    Mpu6050Accelerometer chip = probed();
    InSequence order;
    expect_configure(0x00, 79, 0x08);  // DLPF_CFG 0: 8000 / 80 = 100 Hz; +-4 g
    chip.configure({.range_g = 4, .filter_hz = 1000, .sample_rate_hz = 100});
}

TEST_F(Mpu6050Test, OnAnMpu6500TheAccelerometersOwnFilterRegisterGetsTheCodeToo) {
    Mpu6050Accelerometer chip = probed(0x70);
    InSequence order;
    expect_configure(0x03, 19, 0x08);  // 44 Hz, 1000 / 20 = 50 Hz, +-4 g
    expect_write(kAccelConfig2, 0x03);  // A_DLPF_CFG 3 (44.8 Hz), ACCEL_FCHOICE_B clear
    chip.configure({.range_g = 4, .filter_hz = 50, .sample_rate_hz = 50});
    // The read-back covers ACCEL_CONFIG2 in the same block.
    expect_read(kSmplrtDiv, {19, 0x03, 0x00, 0x08, 0x03});
    expect_read(kPwrMgmt1, {0x01});
    EXPECT_EQ(chip.check_configuration(), "");
    expect_read(kSmplrtDiv, {19, 0x03, 0x00, 0x08, 0x08});  // FCHOICE_B set: the filter bypassed
    expect_read(kPwrMgmt1, {0x01});
    EXPECT_THAT(chip.check_configuration(), HasSubstr("ACCEL_CONFIG2 A_DLPF_CFG reads 0x08, configured 0x03"));
}

TEST_F(Mpu6050Test, AFilterRequestGetsTheWidestBandwidthNotAboveIt) {
    EXPECT_EQ(Mpu6050::filter_for_hz(260), Mpu6050::Filter::Hz260);
    EXPECT_EQ(Mpu6050::filter_for_hz(100), Mpu6050::Filter::Hz94);
    EXPECT_EQ(Mpu6050::filter_for_hz(43.9), Mpu6050::Filter::Hz21);
    EXPECT_EQ(Mpu6050::filter_for_hz(5), Mpu6050::Filter::Hz5);
    EXPECT_EQ(Mpu6050::divider_for(1, Mpu6050::Filter::Hz21), 255) << "the slowest: 3.9 Hz";
    EXPECT_EQ(Mpu6050::divider_for(1000, Mpu6050::Filter::Hz21), 0);
    EXPECT_EQ(Mpu6050::divider_for(333, Mpu6050::Filter::Hz21), 2) << "1000 / 3 = 333.3 Hz keeps up";
}

TEST_F(Mpu6050Test, BadRangeFilterAndRateAreRefusedWithTheAllowedValuesAndNoBusTraffic) {
    Mpu6050Accelerometer chip = probed();  // StrictMock: any bus call fails the test
    try {
        chip.configure({.range_g = 3, .filter_hz = {}, .sample_rate_hz = 15});
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("no +-3 g range: choose 2, 4, 8 or 16 g"));
    }
    try {
        chip.validate({.range_g = 2, .filter_hz = 4, .sample_rate_hz = 15});
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("no low-pass filter of 4 Hz or narrower: its bandwidths are 260, 184, 94, "
                                            "44, 21, 10 and 5 Hz"));
    }
    for (double rate : {0.0, -5.0, 1001.0, std::nan("")}) {
        try {
            chip.validate({.range_g = 2, .filter_hz = {}, .sample_rate_hz = rate});
            FAIL() << rate;
        } catch (const Error& error) {
            EXPECT_THAT(error.what(), HasSubstr("at most 1000 samples a second"));
        }
    }
    EXPECT_FALSE(chip.configured());
}

// --- collect and decode ----------------------------------------------------------------------

TEST_F(Mpu6050Test, CollectIsOneSixByteBlockReadAtAccelXout) {
    Mpu6050Accelerometer chip = configured();
    expect_read(kAccelXout, mpu_block(16384, -8192, 100));
    const std::optional<AccelMeasurement> m = chip.collect();
    ASSERT_TRUE(m.has_value());
    EXPECT_EQ(m->raw, (std::array<std::int16_t, 3>{16384, -8192, 100}));
    EXPECT_DOUBLE_EQ(m->g.x(), 1.0);
    EXPECT_DOUBLE_EQ(m->g.y(), -0.5);
    EXPECT_DOUBLE_EQ(m->g.z(), 100.0 / 16384);
    EXPECT_EQ(m->lsb_per_g, 16384);
    EXPECT_FALSE(m->saturated);
}

TEST_F(Mpu6050Test, CollectBeforeConfigureIsAnError) {
    Mpu6050Accelerometer chip = probed();
    EXPECT_THROW(chip.collect(), Error);
}

TEST_F(Mpu6050Test, DecodeIsBigEndianSignExtendedAndARailIsNaN) {
    const std::array<std::uint8_t, 6> block{0x80, 0x00, 0x7F, 0xFF, 0xFF, 0xFE};  // -32768, 32767, -2
    const Mpu6050::Reading r = Mpu6050::decode(block, Mpu6050::Range::G4);
    EXPECT_EQ(r.raw, (std::array<std::int16_t, 3>{-32768, 32767, -2}));
    EXPECT_TRUE(r.saturated[0]);
    EXPECT_TRUE(r.saturated[1]);
    EXPECT_FALSE(r.saturated[2]);
    EXPECT_TRUE(std::isnan(r.g.x()));
    EXPECT_TRUE(std::isnan(r.g.y()));
    EXPECT_DOUBLE_EQ(r.g.z(), -2.0 / 8192);
    EXPECT_TRUE(r.any_saturated());
    const std::array<std::uint8_t, 6> near{0x80, 0x01, 0x7F, 0xFE, 0x01, 0x00};  // one count inside the rails
    const Mpu6050::Reading inside = Mpu6050::decode(near, Mpu6050::Range::G16);
    EXPECT_FALSE(inside.any_saturated());
    EXPECT_DOUBLE_EQ(inside.g.x(), -32767.0 / 2048);
    EXPECT_DOUBLE_EQ(inside.g.z(), 256.0 / 2048);
}

// --- check_configuration -------------------------------------------------------------------

TEST_F(Mpu6050Test, CheckConfigurationReadsTheBlockAndPowerManagementBack) {
    Mpu6050Accelerometer chip = configured();
    InSequence order;
    expect_read(kSmplrtDiv, {65, 0x04 | 0x08, 0x18, 0x00});  // EXT_SYNC bits and the gyro's range are not ours
    expect_read(kPwrMgmt1, {0x01});
    EXPECT_EQ(chip.check_configuration(), "");
}

TEST_F(Mpu6050Test, AfterAPowerGlitchTheChipIsAsleepAgainAndTheWordsSaySo) {
    Mpu6050Accelerometer chip = configured();
    InSequence order;
    expect_read(kSmplrtDiv, {0x00, 0x00, 0x00, 0x00});
    expect_read(kPwrMgmt1, {0x40});
    const std::string text = chip.check_configuration();
    EXPECT_THAT(text, HasSubstr("PWR_MGMT_1 reads 0x40 (asleep), configured 0x01"));
    EXPECT_THAT(text, HasSubstr("SMPLRT_DIV reads 0x00, configured 0x41"));
    EXPECT_THAT(text, HasSubstr("CONFIG DLPF_CFG reads 0x00, configured 0x04"));
    EXPECT_THAT(text, HasSubstr("the chip was reset"));
    EXPECT_THAT(text, HasSubstr("shut the bypass to any magnetometer behind it"));
}

TEST_F(Mpu6050Test, ARangeThatChangedIsNamed) {
    Mpu6050Accelerometer chip = configured();
    InSequence order;
    expect_read(kSmplrtDiv, {65, 0x04, 0x00, 0x10});
    expect_read(kPwrMgmt1, {0x01});
    const std::string text = chip.check_configuration();
    EXPECT_THAT(text, HasSubstr("ACCEL_CONFIG reads 0x10, configured 0x00"));
    EXPECT_THAT(text, ::testing::Not(HasSubstr("reset")));
}

// --- self-test -----------------------------------------------------------------------------

// Trim codes X 1, Y 31, Z 16 (FT 4096 * 0.34 = 1392.64, 4096 * 0.92 = 3768.32,
// 4096 * sqrt(0.34 * 0.92) = 2290.83). The gyro's codes fill bits 4:0 of 0x0D..0x0F, which a
// driver must mask out.
const std::vector<std::uint8_t> kMpuTrimRegisters{0x1F, 0xE0 | 0x1F, 0x80 | 0x1F, (0x1 << 4) | (0x3 << 2) | 0x0};
constexpr double kMpuFtX = 1392.64, kMpuFtY = 3768.32, kMpuFtZ = 2290.83;

class Mpu6050SelfTest : public Mpu6050Test {
protected:
    // Eight samples alternating one count either side of the mean.
    void expect_samples(int x, int y, int z) {
        for (int i = 0; i < Mpu6050::kSelfTestSamples; ++i) {
            const int d = i % 2 == 0 ? 1 : -1;
            expect_read(kAccelXout, mpu_block(x + d, y - d, z + d));
        }
    }
    void expect_self_test(int x_response, int y_response, int z_response) {
        expect_write(kAccelConfig, 0x10);  // +-8 g, self-test off
        expect_samples(100, -50, 4096);
        expect_write(kAccelConfig, 0xF0);  // XA_ST YA_ST ZA_ST at +-8 g
        expect_samples(100 + x_response, -50 + y_response, 4096 + z_response);
        expect_read(kSelfTestX, kMpuTrimRegisters);
        expect_configure(0x04, 65, 0x00);  // restored
    }
};

TEST_F(Mpu6050SelfTest, TrimCodesJoinTheHighBitsWithoutTheGyroCodes) {
    const std::array<std::uint8_t, 4> registers{0x1F, 0xFF, 0x9F, 0x1C};
    EXPECT_EQ(Mpu6050::accel_trim_codes(registers), (std::array<int, 3>{1, 31, 16}));
    EXPECT_NEAR(Mpu6050::factory_trim(1), kMpuFtX, 0.01);
    EXPECT_NEAR(Mpu6050::factory_trim(31), kMpuFtY, 0.01);
    EXPECT_NEAR(Mpu6050::factory_trim(16), kMpuFtZ, 0.01);
    EXPECT_EQ(Mpu6050::factory_trim(0), 0);
}

TEST_F(Mpu6050SelfTest, PassesWithinFourteenPercentAndRestoresTheConfiguration) {
    Mpu6050Accelerometer chip = configured();
    InSequence order;
    expect_self_test(1393, 3768 + 500, 2291 - 300);  // +0.0 %, +13.3 %, -13.1 %
    const std::optional<SelfTestReport> report = chip.self_test();
    ASSERT_TRUE(report.has_value());
    EXPECT_TRUE(report->passed) << report->details;
    EXPECT_THAT(report->summary, HasSubstr("MPU6050 self-test passed at +-8 g"));
    EXPECT_THAT(report->summary, HasSubstr("X +0.0 %, Y +13.3 %, Z -13.1 %"));
    EXPECT_THAT(report->details, HasSubstr("1393"));
    // Two settles and a sample period (1 / 15.15 Hz) before each of the 16 reads.
    ASSERT_EQ(sleeps.size(), 2u + 2 * Mpu6050::kSelfTestSamples);
    EXPECT_EQ(sleeps[0], microseconds(100'000));
    EXPECT_EQ(sleeps[1], microseconds(66'000));
    EXPECT_EQ(sleeps[1 + Mpu6050::kSelfTestSamples], microseconds(100'000));
}

TEST_F(Mpu6050SelfTest, AResponseFifteenPercentOffFails) {
    Mpu6050Accelerometer chip = configured();
    InSequence order;
    expect_self_test(1393, 3768, 2634);  // Z +15.0 %
    const Mpu6050::SelfTestResult result = chip.driver().self_test();
    EXPECT_FALSE(result.passed);
    EXPECT_EQ(result.axes[2].trim_code, 16);
    EXPECT_NEAR(result.axes[2].response(), 2634, 1e-9);
    EXPECT_NEAR(result.axes[2].change(), 0.150, 0.001);
    EXPECT_THAT(result.summary, HasSubstr("FAILED"));
}

// The tables' last entries are the datasheet's (16 g at 2048 LSB/g, the 5 Hz filter's 19 ms);
// one code past them is refused in words, never read past the table.
TEST(Mpu6050Tables, TheLastRangeAndFilterAreTheDatasheetsAndOnePastThemIsRefused) {
    EXPECT_EQ(Mpu6050::range_g(Mpu6050::Range::G16), 16);
    EXPECT_EQ(Mpu6050::lsb_per_g(Mpu6050::Range::G16), 2048);
    EXPECT_THAT([] { Mpu6050::range_g(static_cast<Mpu6050::Range>(4)); },
                ::testing::ThrowsMessage<Error>(HasSubstr("AFS_SEL code 4 is not one of 0..3")));
    EXPECT_THAT([] { Mpu6050::lsb_per_g(static_cast<Mpu6050::Range>(4)); }, ::testing::Throws<Error>());
    EXPECT_EQ(Mpu6050::filter_hz(Mpu6050::Filter::Hz5), 5);
    EXPECT_EQ(Mpu6050::filter_delay_ms(Mpu6050::Filter::Hz5), 19.0);
    EXPECT_THAT([] { Mpu6050::filter_hz(static_cast<Mpu6050::Filter>(7)); },
                ::testing::ThrowsMessage<Error>(HasSubstr("DLPF_CFG code 7 is not one of 0..6")));
    EXPECT_THAT([] { Mpu6050::filter_delay_ms(static_cast<Mpu6050::Filter>(7)); }, ::testing::Throws<Error>());
}

// The change from the factory trim is relative to it, whatever its size (a trim of one count
// too); a trim of zero is no trim at all, and no change can be computed.
TEST(Mpu6050SelfTestAxis, TheChangeIsRelativeToAnyTrimAndNoneWithoutOne) {
    EXPECT_DOUBLE_EQ((Mpu6050::SelfTestAxis{.trim_code = 1, .factory_trim = 1, .off = 2, .on = 3.5}).change(), 0.5);
    EXPECT_DOUBLE_EQ((Mpu6050::SelfTestAxis{.trim_code = 9, .factory_trim = 2000, .off = 100, .on = 1900}).change(),
                     -0.1);
    EXPECT_TRUE(std::isnan((Mpu6050::SelfTestAxis{.trim_code = 0, .factory_trim = 0, .off = 0, .on = 900}).change()));
}

TEST_F(Mpu6050SelfTest, NoFactoryTrimIsAFailNotAPass) {
    Mpu6050Accelerometer chip = configured();
    InSequence order;
    expect_write(kAccelConfig, 0x10);
    expect_samples(0, 0, 4096);
    expect_write(kAccelConfig, 0xF0);
    expect_samples(1400, 1400, 5500);
    expect_read(kSelfTestX, {0x00, 0x00, 0x00, 0x00});
    expect_configure(0x04, 65, 0x00);
    const Mpu6050::SelfTestResult result = chip.driver().self_test();
    EXPECT_FALSE(result.passed);
    EXPECT_THAT(result.summary, HasSubstr("a factory trim code of 0 means no trim was stored"));
}

TEST_F(Mpu6050SelfTest, ABusErrorHalfwayStillRestoresTheConfigurationThenPropagates) {
    Mpu6050Accelerometer chip = configured();
    InSequence order;
    expect_write(kAccelConfig, 0x10);
    expect_samples(100, -50, 4096);
    expect_write(kAccelConfig, 0xF0);
    EXPECT_CALL(bus, read_registers(kAccelXout, SpanOfSize(6)))
        .WillOnce(Throw(i2c::BusError("bus broke (errno 5)", EIO)));
    expect_configure(0x04, 65, 0x00);  // the self-test bits are cleared again
    try {
        chip.self_test();
        FAIL() << "self_test() swallowed a bus error";
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EIO);
    }
}

TEST_F(Mpu6050SelfTest, NeedsConfigureFirstAndTouchesNothingOtherwise) {
    Mpu6050Accelerometer chip = probed();
    try {
        chip.self_test();
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("needs configure() first"));
    }
}

// The MPU6500/9250's test: +-2 g, 1 kHz, the 99 Hz filter, 8-bit codes. X code 1 gives
// ST_OTP 2620, Z code 101 gives 2620 * 1.01^100 = 7086.6; Y has no trim (code 0): its response
// must lie in 225..675 mg, 3686.4..11059.2 counts.
class Mpu6500SelfTest : public Mpu6050SelfTest {
protected:
    void expect_mpu6500_self_test(int x_response, int y_response, int z_response) {
        expect_write(kSmplrtDiv, 0x00);
        expect_write(kAccelConfig2, 0x02);
        expect_write(kAccelConfig, 0x00);
        expect_samples(30, -40, 16384);
        expect_write(kAccelConfig, 0xE0);
        expect_samples(30 + x_response, -40 + y_response, 16384 + z_response);
        expect_read(kSelfTestX, {1, 0, 101});
        expect_configure(0x04, 65, 0x00);  // restored, ACCEL_CONFIG2 too
        expect_write(kAccelConfig2, 0x04);
    }
};

TEST_F(Mpu6500SelfTest, TheFactoryTrimIs2620TimesOnePercentPerCode) {
    EXPECT_DOUBLE_EQ(Mpu6050::mpu6500_factory_trim(1), 2620);
    EXPECT_NEAR(Mpu6050::mpu6500_factory_trim(101), 7086.6, 0.1);
    EXPECT_EQ(Mpu6050::mpu6500_factory_trim(0), 0);
}

TEST_F(Mpu6500SelfTest, PassesWithinHalfToOneAndAHalfOfTheTrimOrTheWindowWithoutOne) {
    Mpu6050Accelerometer chip = configured(0x70);
    InSequence order;
    expect_mpu6500_self_test(3668, 5000, 7087);  // 140 %, 5000 counts = 305 mg, 100 %
    const std::optional<SelfTestReport> report = chip.self_test();
    ASSERT_TRUE(report.has_value());
    EXPECT_TRUE(report->passed) << report->details;
    EXPECT_THAT(report->summary, HasSubstr("MPU6500 self-test passed at +-2 g"));
    EXPECT_THAT(report->summary, HasSubstr("X +40.0 %, Y +305 mg (no trim), Z +0.0 %"));
    EXPECT_THAT(report->summary, HasSubstr("limit +-50 %"));
    EXPECT_THAT(report->summary, HasSubstr("where a factory trim code is 0 the response itself must be 225..675 mg"));
    ASSERT_EQ(sleeps.size(), 2u + 2 * Mpu6050::kSelfTestSamples);
    EXPECT_EQ(sleeps[1], microseconds(5'000));
}

TEST_F(Mpu6500SelfTest, ATooWeakResponseFailsWithOrWithoutATrim) {
    Mpu6050Accelerometer chip = configured(0x70);
    InSequence order;
    expect_mpu6500_self_test(1179, 5000, 7087);  // X at 45 % of its trim
    EXPECT_FALSE(chip.driver().self_test().passed);
    expect_mpu6500_self_test(2620, 3600, 7087);  // Y untrimmed, 220 mg
    EXPECT_FALSE(chip.driver().self_test().passed);
    expect_mpu6500_self_test(2620, 11100, 7087);  // Y untrimmed, 678 mg
    EXPECT_FALSE(chip.driver().self_test().passed);
    expect_mpu6500_self_test(2620, 3700, 7087);  // Y untrimmed, 226 mg
    EXPECT_TRUE(chip.driver().self_test().passed);
}

// --- the bypass ------------------------------------------------------------------------------

class MpuBypass : public Mpu6050Test {
protected:
    // The writes and the read-modify-write reads, before the read-back.
    void expect_enable(std::uint8_t user_ctrl, std::uint8_t user_ctrl_written, std::uint8_t pin_cfg,
                       std::uint8_t pin_cfg_written) {
        expect_write(kPwrMgmt1, 0x01);
        expect_read(kUserCtrl, {user_ctrl});
        expect_write(kUserCtrl, user_ctrl_written);
        expect_read(kIntPinCfg, {pin_cfg});
        expect_write(kIntPinCfg, pin_cfg_written);
    }
    void expect_read_back(std::uint8_t power, std::uint8_t user_ctrl, std::uint8_t pin_cfg) {
        expect_read(kPwrMgmt1, {power});
        expect_read(kUserCtrl, {user_ctrl});
        expect_read(kIntPinCfg, {pin_cfg});
    }
};

TEST_F(MpuBypass, WakesClearsTheMasterSetsTheBypassKeepingOtherBitsThenReadsBack) {
    InSequence order;
    // USER_CTRL: FIFO_EN (0x40) and I2C_MST_EN (0x20) and FIFO_RESET... 0x44 stays; INT_PIN_CFG
    // keeps INT_RD_CLEAR (0x10).
    expect_enable(0x64, 0x44, 0x10, 0x12);
    expect_read_back(0x01, 0x44, 0x12);
    enable_mpu_bypass(bus);  // StrictMock: no DEVICE_RESET, nothing else written
}

TEST_F(MpuBypass, AMasterBitThatDoesNotClearNamesUserCtrl) {
    InSequence order;
    expect_enable(0x20, 0x00, 0x00, 0x02);
    expect_read_back(0x01, 0x20, 0x02);
    try {
        enable_mpu_bypass(bus);
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("USER_CTRL (0x6a) reads 0x20 with I2C_MST_EN (bit 5) still set"));
        EXPECT_THAT(error.what(), HasSubstr("mock bus address 0x68"));
    }
}

TEST_F(MpuBypass, ABypassBitThatDoesNotSetNamesIntPinCfg) {
    InSequence order;
    expect_enable(0x00, 0x00, 0x00, 0x02);
    expect_read_back(0x01, 0x00, 0x00);
    try {
        enable_mpu_bypass(bus);
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("INT_PIN_CFG (0x37) reads 0x00 with I2C_BYPASS_EN (bit 1) clear"));
    }
}

TEST_F(MpuBypass, AChipThatStaysAsleepNamesPwrMgmt1) {
    InSequence order;
    expect_enable(0x00, 0x00, 0x00, 0x02);
    expect_read_back(0x40, 0x00, 0x02);
    try {
        enable_mpu_bypass(bus);
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("PWR_MGMT_1 (0x6b) reads 0x40 (SLEEP set)"));
    }
}

TEST_F(MpuBypass, ConfigureAfterwardsLeavesTheBypassRegistersAlone) {
    InSequence order;
    expect_enable(0x00, 0x00, 0x00, 0x02);
    expect_read_back(0x01, 0x00, 0x02);
    enable_mpu_bypass(bus);
    // configure() writes PWR_MGMT_1 0x01 (no reset) and three filter/rate/range registers, and
    // never USER_CTRL or INT_PIN_CFG (StrictMock).
    Mpu6050Accelerometer chip = configured();
    EXPECT_TRUE(chip.configured());
}

TEST_F(MpuBypass, ANackPropagatesAsABusError) {
    EXPECT_CALL(bus, write_register(kPwrMgmt1, 0x01)).WillOnce(Throw(i2c::BusError("no ack (errno 121)", EREMOTEIO)));
    try {
        enable_mpu_bypass(bus);
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
    }
}

}  // namespace
}  // namespace magcald::chip::test_mpu6050
