// The ADXL345 driver: exact register traffic against the GoogleMock bus (probe, configure,
// collect, the read-back check, the self-test and its restore) and the pure decoding.
#include "magcald/chip/adxl345/adxl345.hpp"
#include "magcald/chip/adxl345/adxl345_accelerometer.hpp"
#include "mocks/mock_i2c_device.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <vector>

// A namespace of its own: the register names below are the ADXL345's.
namespace magcald::chip::test_adxl345 {
namespace {

using ::testing::AnyNumber;
using ::testing::HasSubstr;
using ::testing::InSequence;
using ::testing::Not;
using ::testing::Return;
using ::testing::StrictMock;
using ::testing::Throw;
using magcald::testing::FillRegisters;
using magcald::testing::MockI2cDevice;
using magcald::testing::SpanOfSize;
using std::chrono::microseconds;

constexpr std::uint8_t kDevId = 0x00, kBwRate = 0x2C, kPowerCtl = 0x2D, kIntSource = 0x30, kDataFormat = 0x31,
                       kDataX0 = 0x32;

std::vector<std::uint8_t> adxl_xyz(int x, int y, int z) {
    std::vector<std::uint8_t> bytes;
    for (int v : {x, y, z}) {
        const auto u = static_cast<std::uint16_t>(static_cast<std::int16_t>(v));
        bytes.push_back(static_cast<std::uint8_t>(u & 0xff));
        bytes.push_back(static_cast<std::uint8_t>(u >> 8));
    }
    return bytes;
}

// The block 0x30..0x37: INT_SOURCE, DATA_FORMAT, then X Y Z little-endian.
std::vector<std::uint8_t> adxl_block(std::uint8_t int_source, std::uint8_t data_format, int x, int y, int z) {
    std::vector<std::uint8_t> bytes{int_source, data_format};
    for (std::uint8_t b : adxl_xyz(x, y, z)) bytes.push_back(b);
    return bytes;
}

class Adxl345Test : public ::testing::Test {
protected:
    Adxl345Test() {
        ON_CALL(bus, description()).WillByDefault(Return(std::string("mock bus address 0x53")));
        EXPECT_CALL(bus, description()).Times(AnyNumber());
    }

    void expect_read(std::uint8_t reg, std::vector<std::uint8_t> bytes) {
        EXPECT_CALL(bus, read_registers(reg, SpanOfSize(bytes.size()))).WillOnce(FillRegisters(bytes));
    }
    void expect_write(std::uint8_t reg, std::uint8_t value) { EXPECT_CALL(bus, write_register(reg, value)); }
    // Standby, rate, format, measure (inside an InSequence).
    void expect_configure(std::uint8_t rate, std::uint8_t format) {
        expect_write(kPowerCtl, 0x00);
        expect_write(kBwRate, rate);
        expect_write(kDataFormat, format);
        expect_write(kPowerCtl, 0x08);
    }

    Adxl345Accelerometer probed() {
        expect_read(kDevId, {0xE5});
        auto chip = Adxl345::probe(bus, [this](microseconds d) { sleeps.push_back(d); });
        if (!chip) throw std::logic_error("probe failed in the fixture");
        ::testing::Mock::VerifyAndClearExpectations(&bus);
        EXPECT_CALL(bus, description()).Times(AnyNumber());
        return Adxl345Accelerometer(std::move(*chip), 0x53);
    }
    // Defaults: +-2 g full resolution, 25 Hz (the slowest rate above 15 Hz).
    Adxl345Accelerometer configured() {
        Adxl345Accelerometer chip = probed();
        InSequence order;
        expect_configure(0x08, 0x08);
        chip.configure({});
        ::testing::Mock::VerifyAndClearExpectations(&bus);
        EXPECT_CALL(bus, description()).Times(AnyNumber());
        return chip;
    }

    StrictMock<MockI2cDevice> bus;
    std::vector<microseconds> sleeps;
};

// --- probe ---------------------------------------------------------------------------------

TEST_F(Adxl345Test, ProbeReadsDevidOnlyAndWritesNothing) {
    expect_read(kDevId, {0xE5});
    auto chip = Adxl345::probe(bus);
    ASSERT_TRUE(chip.has_value());
    EXPECT_FALSE(chip->configured());
}

TEST_F(Adxl345Test, AWrongDevidIsNotAnAdxlAndTheWordsNameTheValueAndWhatWasExpected) {
    expect_read(kDevId, {0x68});
    EXPECT_FALSE(Adxl345::probe(bus).has_value());
    expect_read(kDevId, {0x68});
    const std::string text = Adxl345::probe_error(bus);
    EXPECT_THAT(text, HasSubstr("no ADXL345 on mock bus address 0x53: DEVID (0x00) reads 0x68, expected 0xe5"));
    EXPECT_THAT(text, HasSubstr("0x53 (ALT ADDRESS low, the GY-85) or 0x1d"));
}

TEST_F(Adxl345Test, ANackDuringProbeKeepsErrnoAndGainsTheAddressHint) {
    EXPECT_CALL(bus, read_registers(kDevId, SpanOfSize(1)))
        .WillOnce(Throw(i2c::BusError("reading 1 registers from 0x00 failed: No such device (errno 6)", ENXIO)));
    try {
        Adxl345::probe(bus);
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), ENXIO);
        EXPECT_THAT(error.what(), HasSubstr("no device acknowledged"));
    }
}

// --- configure -----------------------------------------------------------------------------

TEST_F(Adxl345Test, ConfigureGoesThroughStandbyAndPicksTheSlowestRateThatKeepsUp) {
    Adxl345Accelerometer chip = probed();
    InSequence order;
    expect_configure(0x08, 0x08);  // 25 Hz; FULL_RES, +-2 g
    const Schedule schedule = chip.configure({});
    EXPECT_TRUE(chip.configured());
    EXPECT_EQ(schedule.period, microseconds(40'000));
    EXPECT_EQ(schedule.first_data, microseconds(1'400 + 44'000));  // 1.4 ms + 1.1 / ODR
    EXPECT_EQ(chip.describe_settings(), "+-2 g, 12.5 Hz low-pass, 25 Hz");

    expect_configure(0x0A, 0x0B);  // exactly 100 Hz; +-16 g
    chip.configure({.range_g = 16, .filter_hz = {}, .sample_rate_hz = 100});
    expect_configure(0x0B, 0x09);  // 100.5 Hz needs 200 Hz; +-4 g
    chip.configure({.range_g = 4, .filter_hz = {}, .sample_rate_hz = 100.5});
    expect_configure(0x0D, 0x0A);  // 800 Hz, the fastest on I2C; +-8 g
    chip.configure({.range_g = 8, .filter_hz = {}, .sample_rate_hz = 800});
}

TEST_F(Adxl345Test, AFilterChoosesTheRateWhoseBandwidthIsTheWidestNotAboveIt) {
    Adxl345Accelerometer chip = probed();
    InSequence order;
    expect_configure(0x0A, 0x08);  // 50 Hz bandwidth: 100 Hz output rate
    chip.configure({.range_g = 2, .filter_hz = 50, .sample_rate_hz = 15});
    EXPECT_EQ(chip.describe_settings(), "+-2 g, 50 Hz low-pass, 100 Hz");
    expect_configure(0x08, 0x08);  // 20 Hz asked: 12.5 Hz bandwidth, 25 Hz, still above 15 Hz
    chip.configure({.range_g = 2, .filter_hz = 20, .sample_rate_hz = 15});
    EXPECT_EQ(Adxl345::rate_code_for_filter(1e6), 0x0D);
    EXPECT_EQ(Adxl345::rate_code_for_filter(0.05), 0x00);
}

TEST_F(Adxl345Test, BadRangeRateAndFilterAreRefusedWithTheAllowedValuesAndNoBusTraffic) {
    Adxl345Accelerometer chip = probed();  // StrictMock: any bus call fails the test
    try {
        chip.configure({.range_g = 6, .filter_hz = {}, .sample_rate_hz = 15});
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("no +-6 g range: choose 2, 4, 8 or 16 g"));
    }
    for (double rate : {0.0, 801.0, std::nan("")}) {
        try {
            chip.validate({.range_g = 2, .filter_hz = {}, .sample_rate_hz = rate});
            FAIL() << rate;
        } catch (const Error& error) {
            EXPECT_THAT(error.what(), HasSubstr("at most 800 samples a second"));
        }
    }
    try {
        chip.validate({.range_g = 2, .filter_hz = 5, .sample_rate_hz = 15});
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("a 5 Hz filter means a 6.25 Hz output rate, slower than the 15 Hz sample "
                                            "rate; choose a filter of at least 12.5 Hz"));
    }
    try {
        chip.validate({.range_g = 2, .filter_hz = 0.01, .sample_rate_hz = 15});
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("no low-pass filter of 0.01 Hz or narrower"));
    }
    EXPECT_FALSE(chip.configured());
}

// The tables' last entries are real (16 g, 3200 Hz); one past them is an error in words, never
// a read past the table.
TEST(Adxl345Tables, TheLastRangeAndRateAreTheDatasheetsAndOnePastThemIsRefused) {
    EXPECT_EQ(Adxl345::range_g(Adxl345::Range::G16), 16);
    EXPECT_THAT([] { Adxl345::range_g(static_cast<Adxl345::Range>(4)); },
                ::testing::ThrowsMessage<Error>(HasSubstr("range code 4 is not one of 0..3")));
    EXPECT_EQ(Adxl345::rate_hz(0x0F), 3200.0);
    EXPECT_EQ(Adxl345::rate_hz(0x00), 0.09765625) << "3200 Hz halved fifteen times";
    EXPECT_THAT([] { Adxl345::rate_hz(0x10); },
                ::testing::ThrowsMessage<Error>(HasSubstr("rate code 0x10 is not one of 0x00..0x0f")));
}

// --- collect and decode ----------------------------------------------------------------------

TEST_F(Adxl345Test, CollectIsOneEightByteBlockReadFromIntSource) {
    Adxl345Accelerometer chip = configured();
    expect_read(kIntSource, adxl_block(0x83, 0x08, 256, -128, 300));
    const std::optional<AccelMeasurement> m = chip.collect();
    ASSERT_TRUE(m.has_value());
    EXPECT_EQ(m->raw, (std::array<std::int16_t, 3>{256, -128, 300}));
    EXPECT_DOUBLE_EQ(m->g.x(), 1.0);
    EXPECT_DOUBLE_EQ(m->g.y(), -0.5);
    EXPECT_DOUBLE_EQ(m->g.z(), 300.0 / 256);
    EXPECT_EQ(m->lsb_per_g, 256);
    EXPECT_FALSE(m->saturated);
}

TEST_F(Adxl345Test, CollectSaysNothingNewWhenDataReadyIsClear) {
    Adxl345Accelerometer chip = configured();
    expect_read(kIntSource, adxl_block(0x02, 0x08, 256, 0, 0));  // WATERMARK only
    EXPECT_FALSE(chip.collect().has_value());
}

TEST_F(Adxl345Test, DecodeIsLittleEndianSignExtendedAndTheRangesRailIsNaN) {
    // +-2 g full resolution: 10 bits, -512..511.
    std::vector<std::uint8_t> b = adxl_block(0x80, 0x08, -512, 511, -2);
    Adxl345::Reading r = Adxl345::decode(std::span<const std::uint8_t, 8>(b.data(), 8), Adxl345::Range::G2);
    EXPECT_TRUE(r.data_ready);
    EXPECT_EQ(r.raw, (std::array<std::int16_t, 3>{-512, 511, -2}));
    EXPECT_TRUE(r.saturated[0] && r.saturated[1]);
    EXPECT_FALSE(r.saturated[2]);
    EXPECT_TRUE(std::isnan(r.g.x()) && std::isnan(r.g.y()));
    EXPECT_DOUBLE_EQ(r.g.z(), -2.0 / 256);
    b = adxl_block(0x80, 0x08, -511, 510, 0);
    EXPECT_FALSE(Adxl345::decode(std::span<const std::uint8_t, 8>(b.data(), 8), Adxl345::Range::G2).any_saturated());
    // +-16 g: 13 bits, -4096..4095; 511 is an ordinary 2 g there.
    b = adxl_block(0x80, 0x0B, -4096, 4095, 511);
    r = Adxl345::decode(std::span<const std::uint8_t, 8>(b.data(), 8), Adxl345::Range::G16);
    EXPECT_TRUE(r.saturated[0] && r.saturated[1]);
    EXPECT_FALSE(r.saturated[2]);
    EXPECT_DOUBLE_EQ(r.g.z(), 511.0 / 256);
    EXPECT_EQ(Adxl345::output_bits(Adxl345::Range::G4), 11);
    EXPECT_EQ(Adxl345::output_bits(Adxl345::Range::G8), 12);
    // The raw bytes 0x00 0xF0 are -4096 (sign-extended 13 bits).
    const std::array<std::uint8_t, 8> bytes{0x80, 0x0B, 0x00, 0xF0, 0xFF, 0xFF, 0x01, 0x00};
    r = Adxl345::decode(bytes, Adxl345::Range::G16);
    EXPECT_EQ(r.raw, (std::array<std::int16_t, 3>{-4096, -1, 1}));
}

// --- check_configuration -------------------------------------------------------------------

TEST_F(Adxl345Test, CheckConfigurationReadsBwRatePowerCtlAndDataFormatBack) {
    Adxl345Accelerometer chip = configured();
    InSequence order;
    expect_read(kBwRate, {0x08, 0x08});
    expect_read(kDataFormat, {0x08});
    EXPECT_EQ(chip.check_configuration(), "");
}

TEST_F(Adxl345Test, AResetChipReadsStandbyAndTheWordsSaySo) {
    Adxl345Accelerometer chip = configured();
    InSequence order;
    expect_read(kBwRate, {0x0A, 0x00});  // the power-on defaults
    expect_read(kDataFormat, {0x00});
    const std::string text = chip.check_configuration();
    EXPECT_THAT(text, HasSubstr("reads back BW_RATE 0x0a POWER_CTL 0x00 DATA_FORMAT 0x00, configured 0x08 0x08 0x08"));
    EXPECT_THAT(text, HasSubstr("standby"));
    expect_read(kBwRate, {0x08, 0x08});
    expect_read(kDataFormat, {0x0B});
    EXPECT_THAT(chip.check_configuration(), Not(HasSubstr("standby")));
}

// --- self-test -----------------------------------------------------------------------------

class Adxl345SelfTest : public Adxl345Test {
protected:
    void expect_samples(int x, int y, int z) {
        for (int i = 0; i < Adxl345::kSelfTestSamples; ++i) {
            const int d = i % 2 == 0 ? 2 : -2;
            expect_read(kDataX0, adxl_xyz(x + d, y + d, z - d));
        }
    }
    void expect_self_test(int x_change, int y_change, int z_change) {
        expect_configure(0x0A, 0x0B);  // 100 Hz, +-16 g full resolution
        expect_samples(10, -20, 256);
        expect_write(kDataFormat, 0x8B);  // SELF_TEST on
        expect_samples(10 + x_change, -20 + y_change, 256 + z_change);
        expect_configure(0x08, 0x08);  // restored
    }
};

TEST_F(Adxl345SelfTest, PassesInsideTheWindowsAndRestoresTheConfiguration) {
    Adxl345Accelerometer chip = configured();
    InSequence order;
    expect_self_test(300, -300, 500);
    const std::optional<SelfTestReport> report = chip.self_test();
    ASSERT_TRUE(report.has_value());
    EXPECT_TRUE(report->passed) << report->details;
    EXPECT_THAT(report->summary, HasSubstr("ADXL345 self-test passed: change X +300, Y -300, Z +500 counts"));
    // Four samples to settle after each switch, then one period before each of the 20 reads.
    ASSERT_EQ(sleeps.size(), 2u + 2 * Adxl345::kSelfTestSamples);
    EXPECT_EQ(sleeps[0], microseconds(40'000));
    EXPECT_EQ(sleeps[1], microseconds(10'000));
    EXPECT_EQ(sleeps[1 + Adxl345::kSelfTestSamples], microseconds(40'000));
}

TEST_F(Adxl345SelfTest, TheWindowRunsFromTheTwoAndAHalfVoltMinimumToTheThreePointThreeVoltMaximum) {
    EXPECT_EQ(Adxl345::self_test_low(), (std::array<double, 3>{50, -955.8, 75}));
    EXPECT_DOUBLE_EQ(Adxl345::self_test_high()[0], 955.8);
    EXPECT_DOUBLE_EQ(Adxl345::self_test_high()[1], -50);
    EXPECT_DOUBLE_EQ(Adxl345::self_test_high()[2], 1286.25);
    Adxl345Accelerometer chip = configured();
    InSequence order;
    expect_self_test(950, -950, 1280);  // above the 2.5 V maxima, inside the 3.3 V ones
    EXPECT_TRUE(chip.driver().self_test().passed);
}

TEST_F(Adxl345SelfTest, TooSmallAChangeOrTheWrongSignOnYFails) {
    Adxl345Accelerometer chip = configured();
    InSequence order;
    expect_self_test(40, -300, 500);  // X below 50
    Adxl345::SelfTestResult result = chip.driver().self_test();
    EXPECT_FALSE(result.passed);
    EXPECT_THAT(result.summary, HasSubstr("FAILED"));
    expect_self_test(300, 300, 500);  // Y must move negative
    EXPECT_FALSE(chip.driver().self_test().passed);
    expect_self_test(300, -300, 1300);  // Z above 1286
    EXPECT_FALSE(chip.driver().self_test().passed);
}

TEST_F(Adxl345SelfTest, ABusErrorHalfwayStillRestoresTheConfigurationThenPropagates) {
    Adxl345Accelerometer chip = configured();
    InSequence order;
    expect_configure(0x0A, 0x0B);
    expect_samples(10, -20, 256);
    expect_write(kDataFormat, 0x8B);
    EXPECT_CALL(bus, read_registers(kDataX0, SpanOfSize(6))).WillOnce(Throw(i2c::BusError("bus broke (errno 5)", EIO)));
    expect_configure(0x08, 0x08);  // SELF_TEST off again, the configured rate and range back
    try {
        chip.self_test();
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EIO);
    }
}

TEST_F(Adxl345SelfTest, NeedsConfigureFirst) {
    Adxl345Accelerometer chip = probed();
    EXPECT_THROW(chip.self_test(), Error);
}

}  // namespace
}  // namespace magcald::chip::test_adxl345
