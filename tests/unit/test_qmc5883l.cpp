// The QMC5883L driver: exact register traffic against the GoogleMock bus, the pure encoding and
// decoding, and the real driver on the simulated chip.
#include "magcald/chip/qmc5883l/qmc5883l.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/sim/sim_qmc5883l.hpp"
#include "mocks/mock_i2c_device.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <vector>

// A namespace of its own: the register names below are the QMC5883L's, not the HMC5883L's.
namespace magcald::chip::test_qmc5883l {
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
using Settings = Qmc5883l::Settings;

constexpr std::uint8_t kData = 0x00, kStatus = 0x06, kTemperature = 0x07, kControl1 = 0x09, kControl2 = 0x0A,
                       kPeriod = 0x0B;
constexpr std::uint8_t kDrdy = 0x01, kOvl = 0x02, kDor = 0x04;
constexpr std::uint8_t kDefaultControl1 = 0x05;  // OSR 512, 2 G, 50 Hz, continuous

// The block 0x00..0x06: X Y Z little-endian, then the status byte.
std::vector<std::uint8_t> data_block(int x, int y, int z, std::uint8_t status = 0) {
    std::vector<std::uint8_t> bytes;
    for (int v : {x, y, z}) {
        const auto u = static_cast<std::uint16_t>(static_cast<std::int16_t>(v));
        bytes.push_back(static_cast<std::uint8_t>(u & 0xff));
        bytes.push_back(static_cast<std::uint8_t>(u >> 8));
    }
    bytes.push_back(status);
    return bytes;
}

class Qmc5883lTest : public ::testing::Test {
protected:
    Qmc5883lTest() {
        ON_CALL(bus, description()).WillByDefault(Return(std::string("mock bus address 0x0d")));
        EXPECT_CALL(bus, description()).Times(AnyNumber());
    }

    // Registers 0x09..0x0D: control 1, control 2, SET/RESET period, 0x0C, chip ID.
    void expect_identity(std::vector<std::uint8_t> bytes) {
        EXPECT_CALL(bus, read_registers(kControl1, SpanOfSize(5))).WillOnce(FillRegisters(std::move(bytes)));
    }
    void expect_status(std::uint8_t status) {
        EXPECT_CALL(bus, read_registers(kStatus, SpanOfSize(1))).WillOnce(FillRegisters({status}));
    }
    void expect_block(int x, int y, int z, std::uint8_t status = 0) {
        EXPECT_CALL(bus, read_registers(kData, SpanOfSize(7))).WillOnce(FillRegisters(data_block(x, y, z, status)));
    }
    void expect_write(std::uint8_t reg, std::uint8_t value) { EXPECT_CALL(bus, write_register(reg, value)); }
    // configure(): SET/RESET period, control 1, then the draining block read (inside an InSequence).
    void expect_configure(std::uint8_t control1) {
        expect_write(kPeriod, 0x01);
        expect_write(kControl1, control1);
        expect_block(0, 0, 0);
    }

    Qmc5883l probed() {
        expect_identity({0x00, 0x00, 0x00, 0x01, 0xFF});
        auto chip = Qmc5883l::probe(bus, [this](microseconds d) { sleeps.push_back(d); });
        if (!chip) throw std::logic_error("probe failed in the fixture");
        return *chip;
    }
    Qmc5883l configured(const Settings& settings = {}) {
        Qmc5883l chip = probed();
        InSequence order;
        expect_configure(Qmc5883l::control1(settings));
        chip.configure(settings);
        ::testing::Mock::VerifyAndClearExpectations(&bus);
        EXPECT_CALL(bus, description()).Times(AnyNumber());
        return chip;
    }

    StrictMock<MockI2cDevice> bus;
    std::vector<microseconds> sleeps;
};

// --- probe ---------------------------------------------------------------------------------

TEST_F(Qmc5883lTest, ProbeReadsControl1ThroughTheChipIdInOneBlockReadAndWritesNothing) {
    expect_identity({0x1D, 0x00, 0x01, 0x01, 0xFF});  // a chip someone configured already
    EXPECT_TRUE(Qmc5883l::probe(bus).has_value());
}

TEST_F(Qmc5883lTest, AWrongChipIdIsNotAQmcAndTheWordsSaySo) {
    expect_identity({0x00, 0x00, 0x00, 0x00, 0x48});
    EXPECT_FALSE(Qmc5883l::probe(bus).has_value());
    expect_identity({0x00, 0x00, 0x00, 0x00, 0x48});
    const std::string text = Qmc5883l::probe_error(bus);
    EXPECT_THAT(text, HasSubstr("no QMC5883L on mock bus address 0x0d"));
    EXPECT_THAT(text, HasSubstr("registers 0x09..0x0d read 00 00 00 00 48"));
    EXPECT_THAT(text, HasSubstr("chip ID (0x0d) is 0x48, expected 0xff"));
    EXPECT_THAT(text, HasSubstr("HMC5883L at 0x1e"));
}

TEST_F(Qmc5883lTest, AnIdleHighBusReadingAllFfIsNotAQmc) {
    expect_identity({0xFF, 0xFF, 0xFF, 0xFF, 0xFF});
    EXPECT_FALSE(Qmc5883l::probe(bus).has_value());
    const std::string text = Qmc5883l::describe_identity_mismatch("bus", {0xFF, 0xFF, 0xFF, 0xFF, 0xFF});
    EXPECT_THAT(text, HasSubstr("control 1 (0xff) holds reserved MODE/RNG codes"));
    EXPECT_FALSE(Qmc5883l::looks_like_qmc5883l({0x20, 0, 0, 0, 0xFF})) << "RNG 10 is reserved";
    EXPECT_FALSE(Qmc5883l::looks_like_qmc5883l({0x02, 0, 0, 0, 0xFF})) << "MODE 10 is reserved";
    EXPECT_TRUE(Qmc5883l::looks_like_qmc5883l({0xDD, 0, 0, 0, 0xFF})) << "any OSR/ODR with valid MODE and RNG";
}

TEST_F(Qmc5883lTest, OpenThrowsTheMismatchInWords) {
    expect_identity({0x00, 0x00, 0x00, 0x00, 0x00});
    try {
        Qmc5883l::open(bus);
        FAIL() << "open() accepted a wrong chip";
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("chip ID (0x0d) is 0x00"));
    }
}

TEST_F(Qmc5883lTest, ANackDuringProbeKeepsErrnoAndGainsTheAddressHint) {
    EXPECT_CALL(bus, read_registers(kControl1, SpanOfSize(5)))
        .WillOnce(Throw(i2c::BusError("reading 5 registers from 0x09 on /dev/i2c-1 address 0x0d failed: "
                                      "Remote I/O error (errno 121)",
                                      EREMOTEIO)));
    try {
        Qmc5883l::probe(bus);
        FAIL() << "probe() swallowed a bus error";
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
        EXPECT_THAT(error.what(), HasSubstr("Remote I/O error (errno 121)"));
        EXPECT_THAT(error.what(), HasSubstr("no device acknowledged"));
        EXPECT_THAT(error.what(), HasSubstr("HMC5883L at 0x1e"));
    }
}

TEST_F(Qmc5883lTest, OtherBusErrorsDuringProbePropagateUnchanged) {
    EXPECT_CALL(bus, read_registers(kControl1, _)).WillOnce(Throw(i2c::BusError("bus broke (errno 5)", EIO)));
    try {
        Qmc5883l::probe(bus);
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EIO);
        EXPECT_STREQ(error.what(), "bus broke (errno 5)");
    }
}

// --- soft reset and configure --------------------------------------------------------------

TEST_F(Qmc5883lTest, SoftResetWritesSoftRstWaitsThenChecksStandby) {
    Qmc5883l chip = probed();
    InSequence order;
    expect_write(kControl2, 0x80);
    expect_identity({0x00, 0x00, 0x00, 0x01, 0xFF});
    chip.soft_reset();
    EXPECT_EQ(sleeps, (std::vector<microseconds>{microseconds(10'000)}));
    EXPECT_FALSE(chip.configured());
}

// A reset puts the chip in standby with its defaults: a configured driver is no longer, and
// asks for configure() again before it reads.
TEST_F(Qmc5883lTest, ASoftResetUnconfiguresAConfiguredDriver) {
    Qmc5883l chip = configured();
    ASSERT_TRUE(chip.configured());
    InSequence order;
    expect_write(kControl2, 0x80);
    expect_identity({0x00, 0x00, 0x00, 0x01, 0xFF});
    chip.soft_reset();
    EXPECT_FALSE(chip.configured());
    EXPECT_THROW(chip.collect(), Error);
}

TEST_F(Qmc5883lTest, ASoftResetThatDidNotTakeSaysWhatTheRegistersHold) {
    Qmc5883l chip = probed();
    InSequence order;
    expect_write(kControl2, 0x80);
    expect_identity({0x1D, 0x80, 0x01, 0x01, 0xFF});
    try {
        chip.soft_reset();
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("did not come back from its soft reset"));
        EXPECT_THAT(error.what(), HasSubstr("read 1d 80 01 01 ff"));
    }
}

TEST_F(Qmc5883lTest, ConfigureWritesThePeriodThenControl1ThenDrainsTheOldDataSet) {
    Qmc5883l chip = probed();
    InSequence order;
    expect_configure(kDefaultControl1);
    chip.configure({});
    EXPECT_TRUE(chip.configured());
    // The datasheet's own example, 0x1D (p.13).
    expect_configure(0x1D);
    chip.configure({Qmc5883l::OutputRate::Hz200, Qmc5883l::Range::Gauss8, Qmc5883l::Oversampling::X512,
                    Qmc5883l::Mode::Continuous});
    EXPECT_EQ(chip.settings().range, Qmc5883l::Range::Gauss8);
}

TEST_F(Qmc5883lTest, ConfigureRejectsACodeOutsideTheTablesWithoutTouchingTheBus) {
    Qmc5883l chip = probed();
    Settings bad;
    bad.rate = static_cast<Qmc5883l::OutputRate>(7);
    try {
        chip.configure(bad);
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("10, 50, 100, 200 Hz"));
    }
    bad = {};
    bad.range = static_cast<Qmc5883l::Range>(2);
    EXPECT_THROW(chip.configure(bad), Error);
    bad = {};
    bad.mode = static_cast<Qmc5883l::Mode>(2);
    EXPECT_THROW(chip.configure(bad), Error);
    EXPECT_FALSE(chip.configured());
}

TEST(Qmc5883lSettings, Control1EncodesEveryFieldAndOsr64IsC0NotArduPilotsTypo) {
    EXPECT_EQ(Qmc5883l::control1({}), 0x05);
    EXPECT_EQ(Qmc5883l::control1({Qmc5883l::OutputRate::Hz10, Qmc5883l::Range::Gauss2, Qmc5883l::Oversampling::X512,
                                  Qmc5883l::Mode::Standby}),
              0x00);
    EXPECT_EQ(Qmc5883l::control1({Qmc5883l::OutputRate::Hz100, Qmc5883l::Range::Gauss8, Qmc5883l::Oversampling::X64,
                                  Qmc5883l::Mode::Continuous}),
              0xD9);
    EXPECT_EQ(Qmc5883l::control1({Qmc5883l::OutputRate::Hz10, Qmc5883l::Range::Gauss2, Qmc5883l::Oversampling::X128,
                                  Qmc5883l::Mode::Continuous}),
              0x81);
}

TEST(Qmc5883lSettings, NumbersOutsideTheTablesAreRefusedNamingTheAllowedValues) {
    EXPECT_EQ(Qmc5883l::rate_from_hz(200), Qmc5883l::OutputRate::Hz200);
    EXPECT_EQ(Qmc5883l::range_from_gauss(8), Qmc5883l::Range::Gauss8);
    EXPECT_EQ(Qmc5883l::oversampling_from_ratio(64), Qmc5883l::Oversampling::X64);
    auto message = [](auto f) {
        try {
            f();
        } catch (const Error& error) {
            return std::string(error.what());
        }
        return std::string("no error");
    };
    EXPECT_THAT(message([] { Qmc5883l::rate_from_hz(75); }),
                HasSubstr("75 Hz is not supported: choose 10, 50, 100 or 200 Hz"));
    EXPECT_THAT(message([] { Qmc5883l::range_from_gauss(4); }),
                HasSubstr("choose 2 G (12000 LSB/G) or 8 G (3000 LSB/G)"));
    EXPECT_THAT(message([] { Qmc5883l::oversampling_from_ratio(32); }), HasSubstr("choose 64, 128, 256 or 512"));
}

TEST(Qmc5883lSettings, TheScalePerRangeFollowsTheDatasheet) {
    EXPECT_EQ(Qmc5883l::lsb_per_gauss(Qmc5883l::Range::Gauss2), 12000);
    EXPECT_EQ(Qmc5883l::lsb_per_gauss(Qmc5883l::Range::Gauss8), 3000);
    EXPECT_DOUBLE_EQ(Qmc5883l::microtesla_per_lsb(Qmc5883l::Range::Gauss2), 100.0 / 12000);
    EXPECT_DOUBLE_EQ(Qmc5883l::microtesla_per_lsb(Qmc5883l::Range::Gauss8), 100.0 / 3000);
    EXPECT_EQ(Qmc5883l::rate_hz(Qmc5883l::OutputRate::Hz10), 10);
    EXPECT_EQ(Qmc5883l::rate_hz(Qmc5883l::OutputRate::Hz200), 200);
    EXPECT_EQ(Qmc5883l::rate_from_hz(10), Qmc5883l::OutputRate::Hz10) << "the table's first entry";
    EXPECT_THAT([] { Qmc5883l::rate_hz(static_cast<Qmc5883l::OutputRate>(4)); },
                ::testing::ThrowsMessage<Error>(HasSubstr("output rate code 4 is not one of 0..3")))
        << "one past the table";
    EXPECT_EQ(Qmc5883l::oversampling_ratio(Qmc5883l::Oversampling::X256), 256);
}

// --- decoding ------------------------------------------------------------------------------

TEST(Qmc5883lDecode, XYZAreLittleEndianAndScaledToMicrotesla) {
    const std::array<std::uint8_t, 7> block{0x9c, 0xff, 0x2c, 0x01, 0xe0, 0x2e, 0x00};  // -100, 300, 12000
    const auto reading = Qmc5883l::decode(block, Qmc5883l::Range::Gauss2);
    EXPECT_EQ(reading.raw, (std::array<std::int16_t, 3>{-100, 300, 12000}));
    EXPECT_EQ(reading.counts, Eigen::Vector3d(-100, 300, 12000));
    EXPECT_NEAR(reading.field_ut.z(), 100.0, 1e-9) << "12000 counts = 1 G at the 2 G range";
    EXPECT_FALSE(reading.any_saturated());
    EXPECT_NEAR(Qmc5883l::decode(block, Qmc5883l::Range::Gauss8).field_ut.z(), 400.0, 1e-9);
}

TEST(Qmc5883lDecode, SaturationIsPerAxisAtTheRailsAndOvlWithoutARailTrustsNoAxis) {
    auto decode = [](std::vector<std::uint8_t> bytes) {
        std::array<std::uint8_t, 7> block{};
        std::copy(bytes.begin(), bytes.end(), block.begin());
        return Qmc5883l::decode(block, Qmc5883l::Range::Gauss2);
    };
    const auto railed = decode(data_block(32767, 10, -32768, kOvl));
    EXPECT_TRUE(railed.overflow);
    EXPECT_EQ(railed.saturated, (std::array<bool, 3>{true, false, true}));
    EXPECT_TRUE(std::isnan(railed.counts.x()));
    EXPECT_TRUE(std::isnan(railed.field_ut.z()));
    EXPECT_EQ(railed.counts.y(), 10);
    const auto ovl_only = decode(data_block(1, 2, 3, kOvl));
    EXPECT_EQ(ovl_only.saturated, (std::array<bool, 3>{true, true, true}));
    const auto rail_only = decode(data_block(1, 32767, 3, 0));
    EXPECT_EQ(rail_only.saturated, (std::array<bool, 3>{false, true, false})) << "a rail is a bound even without OVL";
    EXPECT_TRUE(decode(data_block(1, 2, 3, kDor)).data_skipped);
}

TEST(Qmc5883lDecode, TemperatureIsRelativeAtAHundredLsbPerDegree) {
    const auto t = Qmc5883l::decode_temperature(0xc4, 0x09);  // 2500
    EXPECT_EQ(t.raw, 2500);
    EXPECT_DOUBLE_EQ(t.relative_c, 25.0);
    EXPECT_DOUBLE_EQ(Qmc5883l::decode_temperature(0x0c, 0xfe).relative_c, -5.0);
}

// --- reading -------------------------------------------------------------------------------

TEST_F(Qmc5883lTest, DataReadyIsOneStatusReadOfBit0) {
    Qmc5883l chip = configured();
    InSequence order;
    expect_status(kDor);  // bit 2 is DOR, not ready (ArduPilot tests it as "ready")
    EXPECT_FALSE(chip.data_ready());
    expect_status(kDrdy);
    EXPECT_TRUE(chip.data_ready());
}

TEST_F(Qmc5883lTest, CollectIsOneSevenByteBlockReadFromXLsb) {
    Qmc5883l chip = configured();
    InSequence order;
    expect_block(-100, 300, 12000);
    const auto reading = chip.collect();
    EXPECT_EQ(reading.counts, Eigen::Vector3d(-100, 300, 12000));
    EXPECT_EQ(reading.range, Qmc5883l::Range::Gauss2);
    EXPECT_FALSE(reading.data_skipped);
}

TEST_F(Qmc5883lTest, ADorSeenByDataReadyIsReportedByTheNextCollectOnly) {
    Qmc5883l chip = configured();
    InSequence order;
    expect_status(kDrdy | kDor);
    EXPECT_TRUE(chip.data_ready());
    expect_block(1, 2, 3);
    EXPECT_TRUE(chip.collect().data_skipped);
    expect_block(1, 2, 3);
    EXPECT_FALSE(chip.collect().data_skipped);
}

TEST_F(Qmc5883lTest, ReadPollsDataReadyThroughTheSleeperThenCollects) {
    Qmc5883l chip = configured();
    InSequence order;
    expect_status(0x00);
    expect_status(0x00);
    expect_status(kDrdy);
    expect_block(7, 8, 9);
    EXPECT_EQ(chip.read().counts, Eigen::Vector3d(7, 8, 9));
    EXPECT_EQ(sleeps, (std::vector<microseconds>{microseconds(5000), microseconds(5000)})) << "a quarter of 20 ms";
}

TEST_F(Qmc5883lTest, ReadRefusesBeforeConfigureAndInStandby) {
    Qmc5883l chip = probed();
    EXPECT_THROW(chip.read(), Error);
    EXPECT_THROW(chip.collect(), Error);
    Settings standby;
    standby.mode = Qmc5883l::Mode::Standby;
    InSequence order;
    expect_configure(0x04);
    chip.configure(standby);
    try {
        chip.read();
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("standby"));
    }
}

TEST_F(Qmc5883lTest, ATimeoutSaysWhetherTheChipFellBackToStandby) {
    Qmc5883l chip = configured();
    EXPECT_CALL(bus, read_registers(kStatus, SpanOfSize(1))).WillRepeatedly(FillRegisters({0x00}));
    EXPECT_CALL(bus, read_registers(kControl1, SpanOfSize(1))).WillOnce(FillRegisters({0x00}));
    try {
        chip.read();
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("mock bus address 0x0d had no new data after 60 ms at 50 Hz"));
        EXPECT_THAT(error.what(), HasSubstr("control 1 reads 0x00 (standby"));
        EXPECT_THAT(error.what(), HasSubstr("configure it again"));
    }
    microseconds total{0};
    for (auto s : sleeps) total += s;
    EXPECT_EQ(total.count(), 60000) << "two 50 Hz periods plus 20 ms slack";
}

TEST_F(Qmc5883lTest, ABusErrorDuringCollectSurfacesWithItsText) {
    Qmc5883l chip = configured();
    EXPECT_CALL(bus, read_registers(kData, SpanOfSize(7)))
        .WillOnce(Throw(i2c::BusError("reading 7 registers from 0x00 on /dev/i2c-1 address 0x0d failed: "
                                      "Input/output error (errno 5)",
                                      EIO)));
    try {
        chip.collect();
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EIO);
        EXPECT_THAT(error.what(), HasSubstr("reading 7 registers from 0x00"));
    }
}

TEST_F(Qmc5883lTest, ReadTemperatureIsOneTwoByteReadFrom0x07) {
    Qmc5883l chip = probed();
    EXPECT_CALL(bus, read_registers(kTemperature, SpanOfSize(2))).WillOnce(FillRegisters({0x10, 0x27}));
    EXPECT_DOUBLE_EQ(chip.read_temperature().relative_c, 100.0);
}

// --- the real driver on the simulated chip -------------------------------------------------

class Qmc5883lOnSim : public ::testing::Test {
protected:
    explicit Qmc5883lOnSim(sim::WorldField field = {50.0, 65.0})
        : sim(sim::SensorModel(field, {}, 12000.0, 7), [this] { return now; }) {}

    Qmc5883l driver() {
        Qmc5883l chip = Qmc5883l::open(sim, [this](microseconds d) { now += d; });
        chip.soft_reset();
        return chip;
    }
    // The chip's noise in microtesla at the settings, from the datasheet's 2 mG.
    static double noise_ut(const Settings& settings) {
        return sim::SimQmc5883l::noise_gauss(static_cast<int>(settings.oversampling)) * 100.0;
    }

    std::chrono::nanoseconds now{0};
    sim::SimQmc5883l sim;
};

TEST_F(Qmc5883lOnSim, ReadingsMatchTheTruthWithinTheNoiseAtBothRanges) {
    Qmc5883l chip = driver();
    for (auto range : {Qmc5883l::Range::Gauss2, Qmc5883l::Range::Gauss8}) {
        Settings settings;
        settings.range = range;
        chip.configure(settings);
        for (double heading : {0.0, 37.0, 90.0, 181.0, 270.0, 333.0}) {
            sim.set_orientation(sim::level_orientation(heading));
            chip.read();  // the set measured before the turn
            const auto reading = chip.read();
            ASSERT_FALSE(reading.any_saturated());
            EXPECT_EQ(reading.range, range);
            const Eigen::Vector3d error = reading.field_ut - sim.truth().body_field_ut;
            // 5 sigma of the noise plus half a count of quantisation.
            const double tolerance = 5 * noise_ut(settings) + Qmc5883l::microtesla_per_lsb(range);
            EXPECT_LT(error.cwiseAbs().maxCoeff(), tolerance) << "heading " << heading;
            const auto measured = heading_degrees(reading.counts.x(), reading.counts.y());
            ASSERT_TRUE(measured.has_value());
            EXPECT_NEAR(std::remainder(*measured - heading, 360.0), 0.0, 2.0);
        }
    }
}

TEST_F(Qmc5883lOnSim, TheRangeChangesTheCountsByFourAndNotTheMicrotesla) {
    sim.set_noise_scale(0.0);
    Qmc5883l chip = driver();
    chip.configure({});
    const auto at2 = chip.read();
    Settings eight;
    eight.range = Qmc5883l::Range::Gauss8;
    chip.configure(eight);
    const auto at8 = chip.read();
    EXPECT_NEAR(at2.counts.x() / at8.counts.x(), 4.0, 0.01);
    EXPECT_NEAR((at2.field_ut - at8.field_ut).norm(), 0.0, 0.05);
}

TEST_F(Qmc5883lOnSim, FollowsAMovingBodyOnTheSimulatedClock) {
    sim.set_motion([](double seconds) { return sim::level_orientation(10.0 * seconds); });
    Qmc5883l chip = driver();
    chip.configure({});
    chip.read();
    now += std::chrono::seconds(3);
    const auto reading = chip.read();
    EXPECT_TRUE(reading.data_skipped) << "150 data sets went unread";
    const double truth = sim.truth().heading_deg;
    EXPECT_NEAR(truth, 30.0, 0.5);
    EXPECT_NEAR(std::remainder(*heading_degrees(reading.counts.x(), reading.counts.y()) - truth, 360.0), 0, 1.5);
}

TEST_F(Qmc5883lOnSim, AStrandedDataLockIsReleasedByConfigure) {
    Qmc5883l chip = driver();
    chip.configure({});
    std::array<std::uint8_t, 1> x_lsb{};
    sim.read_registers(0x00, x_lsb);  // someone's i2cget: the data registers freeze
    chip.configure({});
    EXPECT_NO_THROW(chip.read());
}

TEST_F(Qmc5883lOnSim, TemperatureReadsRelativeDegrees) {
    Qmc5883l chip = driver();
    chip.configure({});
    chip.read();
    const double before = chip.read_temperature().relative_c;
    sim.set_temperature_c(35.0);
    chip.read();
    EXPECT_NEAR(chip.read_temperature().relative_c - before, 10.0, 1e-9);
}

TEST_F(Qmc5883lOnSim, AReplugIsSeenAsStandbyAndAResetAndConfigureRecover) {
    Qmc5883l chip = driver();
    chip.configure({});
    chip.read();
    sim.unplug();
    sim.replug();
    now += std::chrono::milliseconds(1);
    try {
        chip.read();
        FAIL();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("control 1 reads 0x00 (standby"));
    }
    chip.soft_reset();
    chip.configure({});
    EXPECT_NO_THROW(chip.read());
}

TEST_F(Qmc5883lOnSim, NothingAnsweringIsABusErrorWithTheAddressHint) {
    sim.unplug(EREMOTEIO);
    try {
        Qmc5883l::probe(sim);
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
        EXPECT_THAT(error.what(), HasSubstr("a QMC5883L answers at address 0x0d"));
    }
}

TEST(Qmc5883lOnTheWrongChip, AnHmc5883lIsRefusedAndTheWordsNameItsBytes) {
    sim::SimHmc5883l hmc(sim::SensorModel({50.0, 65.0}, {}, 1090.0, 1), [] { return std::chrono::nanoseconds(0); });
    EXPECT_FALSE(Qmc5883l::probe(hmc).has_value());
    // HMC 0x09..0x0d: status, 'H', '4', '3', then its pointer wraps to CRA (0x10).
    EXPECT_THAT(Qmc5883l::probe_error(hmc), HasSubstr("read 00 48 34 33 10"));
}

class Qmc5883lOnStrongField : public Qmc5883lOnSim {
protected:
    Qmc5883lOnStrongField() : Qmc5883lOnSim(sim::WorldField{300.0, 0.0}) {}  // 3 G horizontal
};

TEST_F(Qmc5883lOnStrongField, OverflowIsFlaggedPerAxisAndTheEightGaussRangeCuresIt) {
    sim.set_orientation(sim::level_orientation(0));  // all 3 G on X
    Qmc5883l chip = driver();
    chip.configure({});
    const auto saturated = chip.read();
    EXPECT_TRUE(saturated.overflow);
    EXPECT_EQ(saturated.saturated, (std::array<bool, 3>{true, false, false}));
    EXPECT_EQ(saturated.raw[0], 32767);
    EXPECT_TRUE(std::isnan(saturated.field_ut.x()));
    Settings eight;
    eight.range = Qmc5883l::Range::Gauss8;
    chip.configure(eight);
    const auto fine = chip.read();
    EXPECT_FALSE(fine.overflow);
    EXPECT_FALSE(fine.any_saturated());
    EXPECT_NEAR(fine.field_ut.x(), 300.0, 5 * noise_ut(eight) + 0.1);
}

TEST_F(Qmc5883lOnSim, ForcedOverflowSaturatesEveryAxis) {
    Qmc5883l chip = driver();
    chip.configure({});
    sim.set_forced_overflow(true);
    chip.read();
    const auto reading = chip.read();
    EXPECT_TRUE(reading.overflow);
    EXPECT_EQ(reading.saturated, (std::array<bool, 3>{true, true, true}));
}

}  // namespace
}  // namespace magcald::chip::test_qmc5883l
