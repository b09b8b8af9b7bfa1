// The HMC5883L driver against the GoogleMock bus: exact register traffic, decoding, errors.
#include "magcald/chip/hmc5883l/hmc5883l.hpp"
#include "mocks/mock_i2c_device.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <vector>

// A namespace of its own: the register names below are the HMC5883L's, not the QMC5883L's.
namespace magcald::chip::test_hmc5883l {
namespace {

using ::testing::_;
using ::testing::AnyNumber;
using ::testing::HasSubstr;
using ::testing::InSequence;
using ::testing::StrictMock;
using ::testing::Throw;
using magcald::testing::FillRegisters;
using magcald::testing::MockI2cDevice;
using magcald::testing::SpanOfSize;
using std::chrono::microseconds;

constexpr std::uint8_t kStatus = 0x09, kData = 0x03, kIdA = 0x0A;
constexpr std::uint8_t kCra = 0x00, kCrb = 0x01, kMode = 0x02;
constexpr std::uint8_t kReady = 0x01;

// Six data bytes in chip order (X, Z, Y, big-endian) for sensor-order counts x, y, z.
std::vector<std::uint8_t> chip_bytes(int x, int y, int z) {
    std::vector<std::uint8_t> bytes;
    for (int v : {x, z, y}) {
        const auto u = static_cast<std::uint16_t>(static_cast<std::int16_t>(v));
        bytes.push_back(static_cast<std::uint8_t>(u >> 8));
        bytes.push_back(static_cast<std::uint8_t>(u & 0xff));
    }
    return bytes;
}

class Hmc5883lTest : public ::testing::Test {
protected:
    Hmc5883lTest() { EXPECT_CALL(bus, description()).Times(AnyNumber()); }

    void expect_id(std::vector<std::uint8_t> id) {
        EXPECT_CALL(bus, read_registers(kIdA, SpanOfSize(3))).WillOnce(FillRegisters(std::move(id)));
    }
    void expect_status(std::uint8_t status) {
        EXPECT_CALL(bus, read_registers(kStatus, SpanOfSize(1))).WillOnce(FillRegisters({status}));
    }
    void expect_data(int x, int y, int z) {
        EXPECT_CALL(bus, read_registers(kData, SpanOfSize(6))).WillOnce(FillRegisters(chip_bytes(x, y, z)));
    }
    void expect_ready_data(int x, int y, int z) {
        expect_status(kReady);
        expect_data(x, y, z);
    }
    void expect_write(std::uint8_t reg, std::uint8_t value) { EXPECT_CALL(bus, write_register(reg, value)); }
    // configure(): CRA, CRB, mode, in that order (call inside an InSequence).
    void expect_configure(std::uint8_t cra, std::uint8_t crb, std::uint8_t mode) {
        expect_write(kCra, cra);
        expect_write(kCrb, crb);
        expect_write(kMode, mode);
    }

    Hmc5883l probed() {
        expect_id({'H', '4', '3'});
        auto chip = Hmc5883l::probe(bus, [this](microseconds d) { sleeps.push_back(d); });
        if (!chip) throw std::logic_error("probe failed in the fixture");
        return std::move(*chip);
    }

    // Probes and configures with the defaults (X8, 75 Hz, GN 1, continuous), then reads once
    // so the first-reading drop is behind us.
    Hmc5883l configured_and_primed() {
        Hmc5883l chip = probed();
        InSequence order;
        expect_configure(0x78, 0x20, 0x00);
        chip.configure({});
        expect_ready_data(1, 2, 3);
        expect_ready_data(4, 5, 6);
        chip.read();
        ::testing::Mock::VerifyAndClearExpectations(&bus);
        EXPECT_CALL(bus, description()).Times(AnyNumber());
        sleeps.clear();
        return chip;
    }

    StrictMock<MockI2cDevice> bus;
    std::vector<microseconds> sleeps;
};

// --- probe ---------------------------------------------------------------------------------

TEST_F(Hmc5883lTest, ProbeReadsTheThreeIdRegistersInOneBlockRead) {
    InSequence order;
    expect_id({'H', '4', '3'});
    EXPECT_TRUE(Hmc5883l::probe(bus).has_value());
}

TEST_F(Hmc5883lTest, ProbeRejectsAWrongIdAndTheErrorNamesTheBytesAndTheQmcHint) {
    expect_id({0x00, 0x01, 0x01});
    EXPECT_FALSE(Hmc5883l::probe(bus).has_value());
    expect_id({0x00, 0x01, 0x01});
    const std::string text = Hmc5883l::probe_error(bus);
    EXPECT_THAT(text, HasSubstr("mock bus address 0x1e"));
    EXPECT_THAT(text, HasSubstr("read 00 01 01 (\"...\")"));
    EXPECT_THAT(text, HasSubstr("expected 48 34 33 (\"H43\")"));
    EXPECT_THAT(text, HasSubstr("QMC5883L"));
    EXPECT_THAT(text, HasSubstr("0x0d"));
}

TEST_F(Hmc5883lTest, AnIdStartingWithHIsCalledAnotherHoneywellPartNotAQmc) {
    const std::string text = Hmc5883l::describe_id_mismatch("bus", {'H', '4', '4'});
    EXPECT_THAT(text, HasSubstr("read 48 34 34 (\"H44\")"));
    EXPECT_THAT(text, HasSubstr("another Honeywell part"));
    EXPECT_THAT(text, ::testing::Not(HasSubstr("QMC5883L")));
}

// Only printable ASCII (0x20..0x7e) is shown as itself: a space is, DEL (0x7f) and the bytes
// below 0x20 or above 0x7e are dots, so a terminal never receives a control character.
TEST_F(Hmc5883lTest, TheIdsTextShowsPrintableAsciiAndDotsForTheRest) {
    EXPECT_THAT(Hmc5883l::describe_id_mismatch("bus", {0x20, 0x7e, 0x7f}), HasSubstr("read 20 7e 7f (\" ~.\")"));
    EXPECT_THAT(Hmc5883l::describe_id_mismatch("bus", {0x1f, 0x80, 0xff}), HasSubstr("read 1f 80 ff (\"...\")"));
}

TEST_F(Hmc5883lTest, OpenThrowsTheMismatchInWords) {
    expect_id({'Q', 'M', 'C'});
    try {
        Hmc5883l::open(bus);
        FAIL() << "open() accepted a wrong ID";
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("read 51 4d 43 (\"QMC\")"));
    }
}

TEST_F(Hmc5883lTest, ANackDuringProbeKeepsErrnoAndGainsTheQmcHint) {
    EXPECT_CALL(bus, read_registers(kIdA, SpanOfSize(3)))
        .WillOnce(Throw(i2c::BusError("reading 3 registers from 0x0a on /dev/i2c-1 address 0x1e failed: "
                                      "Remote I/O error (errno 121)",
                                      EREMOTEIO)));
    try {
        Hmc5883l::probe(bus);
        FAIL() << "probe() swallowed a bus error";
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
        EXPECT_THAT(error.what(), HasSubstr("Remote I/O error (errno 121)"));
        EXPECT_THAT(error.what(), HasSubstr("no device acknowledged"));
        EXPECT_THAT(error.what(), HasSubstr("QMC5883L"));
    }
}

TEST_F(Hmc5883lTest, OtherBusErrorsDuringProbePropagateUnchanged) {
    EXPECT_CALL(bus, read_registers(kIdA, _)).WillOnce(Throw(i2c::BusError("bus broke (errno 5)", EIO)));
    try {
        Hmc5883l::probe(bus);
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EIO);
        EXPECT_STREQ(error.what(), "bus broke (errno 5)");
    }
}

// --- configure -----------------------------------------------------------------------------

TEST_F(Hmc5883lTest, ConfigureWritesConfigAThenConfigBThenMode) {
    Hmc5883l chip = probed();
    InSequence order;
    expect_configure(0x78, 0x20, 0x00);  // 8 averaged, 75 Hz, normal bias; GN 1; continuous
    chip.configure({});
    expect_write(kCra, 0x30);  // 2 averaged, 15 Hz
    expect_write(kCrb, 0xA0);  // GN 5
    expect_write(kMode, 0x01); // single
    chip.configure({Hmc5883l::Averaging::X2, Hmc5883l::OutputRate::Hz15, Hmc5883l::Gain::Ga4_7, Hmc5883l::Mode::Single});
    EXPECT_EQ(chip.settings().gain, Hmc5883l::Gain::Ga4_7);
}

TEST_F(Hmc5883lTest, ConfigureRejectsAGainCodeAbove7WithoutTouchingTheBus) {
    Hmc5883l chip = probed();
    Hmc5883l::Settings settings;
    settings.gain = static_cast<Hmc5883l::Gain>(8);
    EXPECT_THROW(chip.configure(settings), Error);
    EXPECT_FALSE(chip.configured());
}

// --- read ----------------------------------------------------------------------------------

TEST_F(Hmc5883lTest, FirstReadAfterConfigureDropsTheStaleDataSetAndPollsReady) {
    Hmc5883l chip = probed();
    InSequence order;
    expect_configure(0x78, 0x20, 0x00);
    chip.configure({});
    expect_status(0x00);            // not ready yet: the driver sleeps and polls again
    expect_ready_data(999, 999, 999);  // taken with the old gain: dropped
    expect_ready_data(100, -200, 300);
    const auto reading = chip.read();
    EXPECT_TRUE(reading.discarded_stale);
    EXPECT_EQ(reading.counts, Eigen::Vector3d(100, -200, 300));
    ASSERT_EQ(sleeps.size(), 1u);
    // It polls an eighth of the 75 Hz period (13333 us) apart: often enough to lose little of
    // a data set's time, seldom enough to leave the bus alone.
    EXPECT_EQ(sleeps[0], microseconds(1666));
}

TEST_F(Hmc5883lTest, ReadDecodesChipOrderXZYBigEndianIntoSensorOrder) {
    Hmc5883l chip = configured_and_primed();
    InSequence order;
    expect_status(kReady);
    // X = -100 (ff 9c), Z = 300 (01 2c), Y = -2048 (f8 00)
    EXPECT_CALL(bus, read_registers(kData, SpanOfSize(6)))
        .WillOnce(FillRegisters({0xff, 0x9c, 0x01, 0x2c, 0xf8, 0x00}));
    const auto reading = chip.read();
    EXPECT_FALSE(reading.discarded_stale);
    EXPECT_FALSE(reading.saturated);
    EXPECT_EQ(reading.raw, (std::array<std::int16_t, 3>{-100, -2048, 300}));
    EXPECT_EQ(reading.counts, Eigen::Vector3d(-100, -2048, 300));
    EXPECT_EQ(reading.gain, Hmc5883l::Gain::Ga1_3);
}

TEST_F(Hmc5883lTest, MinusFourThousandNinetySixIsSaturationNeverAValue) {
    Hmc5883l chip = configured_and_primed();
    InSequence order;
    expect_ready_data(10, 20, -4096);
    const auto reading = chip.read();
    EXPECT_TRUE(reading.saturated);
    EXPECT_EQ(reading.raw[2], -4096);
    EXPECT_TRUE(std::isnan(reading.counts[2]));
    EXPECT_EQ(reading.counts[0], 10);
}

// Each axis saturates on its own: the flag must say so whichever axis it is, not only the last
// one decoded, and only that axis loses its value.
TEST_F(Hmc5883lTest, SaturationOfAnyOneAxisAloneFlagsTheReading) {
    Hmc5883l chip = configured_and_primed();
    for (int axis = 0; axis < 3; ++axis) {
        std::array<int, 3> counts{10, 20, 30};
        counts[static_cast<std::size_t>(axis)] = -4096;
        InSequence order;
        expect_ready_data(counts[0], counts[1], counts[2]);
        const auto reading = chip.read();
        EXPECT_TRUE(reading.saturated) << "axis " << axis;
        for (int other = 0; other < 3; ++other) {
            if (other == axis) EXPECT_TRUE(std::isnan(reading.counts[other])) << "axis " << axis;
            else EXPECT_EQ(reading.counts[other], counts[static_cast<std::size_t>(other)]) << "axis " << axis;
        }
    }
}

TEST_F(Hmc5883lTest, AGainChangeDropsOneReadingAndTheSameGainDoesNot) {
    Hmc5883l chip = configured_and_primed();
    InSequence order;
    Hmc5883l::Settings same;
    expect_configure(0x78, 0x20, 0x00);
    chip.configure(same);
    expect_ready_data(7, 8, 9);
    EXPECT_FALSE(chip.read().discarded_stale);

    Hmc5883l::Settings lower = same;
    lower.gain = Hmc5883l::Gain::Ga2_5;
    expect_configure(0x78, 0x60, 0x00);
    chip.configure(lower);
    expect_ready_data(1090, 1090, 1090);  // old gain
    expect_ready_data(660, 660, 660);
    const auto reading = chip.read();
    EXPECT_TRUE(reading.discarded_stale);
    EXPECT_EQ(reading.counts, Eigen::Vector3d(660, 660, 660));
    EXPECT_EQ(reading.gain, Hmc5883l::Gain::Ga2_5);
    expect_ready_data(661, 661, 661);
    EXPECT_FALSE(chip.read().discarded_stale);
}

// collect()'s caller has waited the old gain's data set out (its schedule is the chip's): the
// drop a gain change asks for is then done, and the next read() takes its data set.
TEST_F(Hmc5883lTest, ACollectAfterAGainChangeTakesTheDropsPlace) {
    Hmc5883l chip = configured_and_primed();
    InSequence order;
    Hmc5883l::Settings lower;
    lower.gain = Hmc5883l::Gain::Ga2_5;
    expect_configure(0x78, 0x60, 0x00);
    chip.configure(lower);
    EXPECT_CALL(bus, read_registers(kData, SpanOfSize(6))).WillOnce(FillRegisters({0x02, 0x94, 0x02, 0x94, 0x02, 0x94}));
    EXPECT_EQ(chip.collect().counts, Eigen::Vector3d(660, 660, 660));
    expect_ready_data(661, 661, 661);
    const auto reading = chip.read();
    EXPECT_FALSE(reading.discarded_stale);
    EXPECT_EQ(reading.counts, Eigen::Vector3d(661, 661, 661));
}

TEST_F(Hmc5883lTest, SingleModeTriggersAMeasurementAndWaitsSixMilliseconds) {
    Hmc5883l chip = probed();
    InSequence order;
    expect_configure(0x78, 0x20, 0x01);
    chip.configure({Hmc5883l::Averaging::X8, Hmc5883l::OutputRate::Hz75, Hmc5883l::Gain::Ga1_3, Hmc5883l::Mode::Single});
    for (int i = 0; i < 2; ++i) {  // the dropped one, then the kept one
        expect_write(kMode, 0x01);
        expect_ready_data(i, i, i);
    }
    EXPECT_EQ(chip.read().counts, Eigen::Vector3d(1, 1, 1));
    EXPECT_EQ(sleeps, (std::vector<microseconds>{microseconds(6000), microseconds(6000)}));
}

TEST_F(Hmc5883lTest, ReadRefusesBeforeConfigureAndInIdleMode) {
    Hmc5883l chip = probed();
    EXPECT_THROW(chip.read(), Error);
    expect_configure(0x78, 0x20, 0x02);
    chip.configure({Hmc5883l::Averaging::X8, Hmc5883l::OutputRate::Hz75, Hmc5883l::Gain::Ga1_3, Hmc5883l::Mode::Idle});
    try {
        chip.read();
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("idle"));
    }
}

TEST_F(Hmc5883lTest, ReadGivesUpWhenReadyNeverComesAndSaysSo) {
    Hmc5883l chip = configured_and_primed();
    EXPECT_CALL(bus, read_registers(kStatus, SpanOfSize(1))).WillRepeatedly(FillRegisters({0x02}));
    try {
        chip.read();
        FAIL();
    } catch (const Error& error) {
        // It waited 37 polls of 1666 us (36 fall short of three periods and the slack, 59999 us).
        EXPECT_THAT(error.what(), HasSubstr("no new data after 61 ms")) << "the time it waited";
        EXPECT_THAT(error.what(), HasSubstr("mock bus address 0x1e"));
        EXPECT_THAT(error.what(), HasSubstr("status register 0x02"));
    }
    microseconds total{0};
    for (auto s : sleeps) total += s;
    // three 75 Hz periods plus 20 ms slack, give or take one poll
    EXPECT_GE(total.count(), 60000);
    EXPECT_LE(total.count(), 63000);
}

TEST_F(Hmc5883lTest, ABusErrorDuringTheDataReadSurfacesWithItsText) {
    Hmc5883l chip = configured_and_primed();
    InSequence order;
    expect_status(kReady);
    EXPECT_CALL(bus, read_registers(kData, SpanOfSize(6)))
        .WillOnce(Throw(i2c::BusError("reading 6 registers from 0x03 on /dev/i2c-1 address 0x1e failed: "
                                      "Input/output error (errno 5)",
                                      EIO)));
    try {
        chip.read();
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EIO);
        EXPECT_THAT(error.what(), HasSubstr("reading 6 registers from 0x03"));
    }
}

// --- self-test -----------------------------------------------------------------------------

class Hmc5883lSelfTest : public Hmc5883lTest {
protected:
    // One attempt's traffic at `gn`, answering with the given positive and negative counts.
    void expect_attempt(std::uint8_t gn, std::array<int, 3> positive, std::array<int, 3> negative) {
        expect_write(kCra, 0x71);  // 8 averaged, 15 Hz, positive bias
        expect_write(kCrb, static_cast<std::uint8_t>(gn << 5));
        expect_write(kMode, 0x00);
        expect_ready_data(0, 0, 0);  // dropped: old gain
        expect_ready_data(positive[0], positive[1], positive[2]);
        expect_write(kCra, 0x72);  // negative bias
        expect_ready_data(0, 0, 0);  // dropped: the bias switch
        expect_ready_data(negative[0], negative[1], negative[2]);
    }
    void expect_restore_defaults() {
        expect_configure(0x78, 0x20, 0x00);
    }
};

TEST_F(Hmc5883lSelfTest, PassesAtGain5WithTheDatasheetTrafficThenRestores) {
    Hmc5883l chip = configured_and_primed();
    InSequence order;
    expect_attempt(5, {452, 450, 421}, {-452, -455, -420});
    expect_restore_defaults();
    const auto result = chip.self_test();
    EXPECT_TRUE(result.passed);
    EXPECT_EQ(result.gain, Hmc5883l::Gain::Ga4_7);
    EXPECT_DOUBLE_EQ(result.low_limit, 243);
    EXPECT_DOUBLE_EQ(result.high_limit, 575);
    EXPECT_EQ(result.axes[1].positive, 450);
    EXPECT_EQ(result.axes[2].negative, -420);
    EXPECT_THAT(result.summary, HasSubstr("passed at gain code 5"));
    EXPECT_EQ(chip.settings(), Hmc5883l::Settings{});
    // The restored gain differs from the test's: the next reading is dropped.
    expect_ready_data(1, 1, 1);
    expect_ready_data(2, 2, 2);
    EXPECT_TRUE(chip.read().discarded_stale);
}

TEST_F(Hmc5883lSelfTest, SaturationAtGain5RetriesAtGain6) {
    Hmc5883l chip = configured_and_primed();
    InSequence order;
    expect_attempt(5, {-4096, 450, 421}, {-452, -455, -420});
    expect_attempt(6, {383, 383, 356}, {-383, -383, -356});
    expect_restore_defaults();
    const auto result = chip.self_test();
    EXPECT_TRUE(result.passed);
    EXPECT_EQ(result.gain, Hmc5883l::Gain::Ga5_6);
    EXPECT_NEAR(result.low_limit, 205.6, 0.1);
    EXPECT_NEAR(result.high_limit, 486.5, 0.1);
}

TEST_F(Hmc5883lSelfTest, AnAxisSaturatedAtEveryGainIsSaidSo) {
    Hmc5883l chip = configured_and_primed();
    InSequence order;
    for (std::uint8_t gn = 5; gn <= 7; ++gn) expect_attempt(gn, {-4096, 450, 421}, {-452, -455, -420});
    expect_restore_defaults();
    const auto result = chip.self_test();
    EXPECT_FALSE(result.passed);
    EXPECT_TRUE(result.saturated);
    EXPECT_THAT(result.summary, HasSubstr("an axis saturated (-4096) even at the lowest gain"));
}

TEST_F(Hmc5883lSelfTest, FailsAfterGain7AndStillRestoresTheSettings) {
    Hmc5883l chip = configured_and_primed();
    InSequence order;
    for (std::uint8_t gn = 5; gn <= 7; ++gn) expect_attempt(gn, {100, 100, 100}, {-100, -100, -100});
    expect_restore_defaults();
    const auto result = chip.self_test();
    EXPECT_FALSE(result.passed);
    EXPECT_EQ(result.gain, Hmc5883l::Gain::Ga8_1);
    EXPECT_THAT(result.summary, HasSubstr("FAILED at gain code 7"));
}

TEST_F(Hmc5883lSelfTest, ANegativeBiasWithTheWrongSignFails) {
    Hmc5883l chip = configured_and_primed();
    InSequence order;
    for (std::uint8_t gn = 5; gn <= 7; ++gn) expect_attempt(gn, {452, 452, 421}, {452, 452, 421});
    expect_restore_defaults();
    EXPECT_FALSE(chip.self_test().passed);
}

// Each bias direction must reach the datasheet's window on its own: a negative-bias reading
// weaker than -low (here -100 on Z, inside +-low at every gain tried) fails however good the
// positive one is; readings exactly at the limits pass.
TEST_F(Hmc5883lSelfTest, ANegativeBiasWeakerThanTheLowerLimitFailsAndTheLimitsThemselvesPass) {
    {
        Hmc5883l chip = configured_and_primed();
        InSequence order;
        for (std::uint8_t gn = 5; gn <= 7; ++gn) expect_attempt(gn, {452, 450, 421}, {-452, -455, -100});
        expect_restore_defaults();
        EXPECT_FALSE(chip.self_test().passed);
    }
    ::testing::Mock::VerifyAndClearExpectations(&bus);
    EXPECT_CALL(bus, description()).Times(AnyNumber());
    Hmc5883l chip = configured_and_primed();
    InSequence order;
    expect_attempt(5, {243, 575, 243}, {-243, -575, -575});
    expect_restore_defaults();
    EXPECT_TRUE(chip.self_test().passed);
}

// The chip's output rate is the slowest one at or above the sample rate asked for: a rate in the
// table is taken as it is (polling 15 Hz from a 30 Hz chip would waste half the data sets), one
// between two entries takes the faster, and anything above 75 Hz gets the fastest.
TEST(Hmc5883lTables, ContinuousSettingsTakeTheSlowestOutputRateAtOrAboveTheSampleRate) {
    const auto rate_for = [](double hz) {
        return Hmc5883l::continuous_settings(Hmc5883l::kDefaultGain, Hmc5883l::Averaging::X8, hz).rate;
    };
    const std::array<double, 7> table{0.75, 1.5, 3, 7.5, 15, 30, 75};
    for (std::uint8_t code = 0; code < table.size(); ++code)
        EXPECT_EQ(rate_for(table[code]), static_cast<Hmc5883l::OutputRate>(code)) << table[code] << " Hz";
    EXPECT_EQ(rate_for(0.1), Hmc5883l::OutputRate::Hz0_75);
    EXPECT_EQ(rate_for(10), Hmc5883l::OutputRate::Hz15);
    EXPECT_EQ(rate_for(16), Hmc5883l::OutputRate::Hz30);
    EXPECT_EQ(rate_for(100), Hmc5883l::OutputRate::Hz75);
}

TEST(Hmc5883lTables, GainsRatesAndLimitsFollowTheDatasheet) {
    const std::array<double, 8> gains{1370, 1090, 820, 660, 440, 390, 330, 230};
    for (std::uint8_t gn = 0; gn < 8; ++gn) {
        const auto gain = static_cast<Hmc5883l::Gain>(gn);
        EXPECT_EQ(Hmc5883l::gain_lsb_per_gauss(gain), gains[gn]);
        EXPECT_EQ(Hmc5883l::gain_for_lsb_per_gauss(gains[gn]), gain);
    }
    EXPECT_THROW(Hmc5883l::gain_lsb_per_gauss(static_cast<Hmc5883l::Gain>(8)), Error);
    EXPECT_EQ(Hmc5883l::gain_for_lsb_per_gauss(1000), std::nullopt);
    EXPECT_EQ(Hmc5883l::gain_choices(), "1370 1090 820 660 440 390 330 230");
    EXPECT_EQ(Hmc5883l::rate_hz(Hmc5883l::OutputRate::Hz0_75), 0.75);
    EXPECT_EQ(Hmc5883l::rate_hz(Hmc5883l::OutputRate::Hz75), 75);
    // Code 7 is "not used" (datasheet table 5): refused in words, never read past the table.
    EXPECT_THAT([] { Hmc5883l::rate_hz(static_cast<Hmc5883l::OutputRate>(7)); },
                ::testing::ThrowsMessage<Error>(HasSubstr("output rate code 7 is out of range 0..6")));
    EXPECT_NEAR(Hmc5883l::self_test_low_limit(Hmc5883l::Gain::Ga8_1), 143.3, 0.1);
    EXPECT_NEAR(Hmc5883l::self_test_high_limit(Hmc5883l::Gain::Ga8_1), 339.1, 0.1);
    EXPECT_EQ(Hmc5883l::config_a(Hmc5883l::Averaging::X8, Hmc5883l::OutputRate::Hz15, Hmc5883l::Bias::Positive),
              0x71);
}

}  // namespace
}  // namespace magcald::chip::test_hmc5883l
