// The chip interface: the exact register traffic of each driver behind it (probe, configure,
// ONE transaction per sample, the configuration read-back) against the GoogleMock bus, the
// per-chip validation words, and the self-test putting the chip back when it fails halfway.
#include "magcald/chip/hmc5883l/hmc5883l_magnetometer.hpp"
#include "magcald/chip/probe.hpp"
#include "magcald/chip/qmc5883l/qmc5883l_magnetometer.hpp"
#include "magcald/chip/sensor.hpp"
#include "magcald/core/text.hpp"
#include "magcald/sim/sim_board.hpp"
#include "mocks/mock_i2c_device.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>

namespace magcald::chip {
namespace {

using ::testing::_;
using ::testing::AnyNumber;
using ::testing::HasSubstr;
using ::testing::InSequence;
using ::testing::Return;
using ::testing::StartsWith;
using ::testing::StrictMock;
using ::testing::Throw;
using magcald::testing::FillRegisters;
using magcald::testing::MockI2cDevice;
using magcald::testing::SpanOfSize;
using namespace std::chrono_literals;

class ChipTraffic : public ::testing::Test {
protected:
    ChipTraffic() { EXPECT_CALL(bus, description()).Times(AnyNumber()); }
    StrictMock<MockI2cDevice> bus;
};

TEST_F(ChipTraffic, TheHmcDescribesItsSettingsAsConfigured) {
    EXPECT_CALL(bus, read_registers(0x0A, SpanOfSize(3))).WillOnce(FillRegisters({'H', '4', '3'}));
    std::unique_ptr<Magnetometer> chip = probe_chip(ChipModel::Hmc5883l, bus, 0x1e, nullptr);
    ASSERT_NE(chip, nullptr);
    EXPECT_CALL(bus, write_register(_, _)).Times(3);
    chip->configure(MeasurementSettings{});
    EXPECT_EQ(chip->describe_settings(), "gain 1090 LSB/G, 8x averaging, output rate 15 Hz");
}

TEST_F(ChipTraffic, HmcConfigureThenOneSixByteReadPerSample) {
    EXPECT_CALL(bus, read_registers(0x0A, SpanOfSize(3))).WillOnce(FillRegisters({'H', '4', '3'}));
    std::unique_ptr<Magnetometer> chip = probe_chip(ChipModel::Hmc5883l, bus, 0x1e, nullptr);
    ASSERT_NE(chip, nullptr);
    {
        InSequence order;
        EXPECT_CALL(bus, write_register(0x00, 0x70));  // 8x averaging, 15 Hz, normal bias
        EXPECT_CALL(bus, write_register(0x01, 0x20));  // 1090 LSB/G
        EXPECT_CALL(bus, write_register(0x02, 0x00));  // continuous
        // Each sample: the six data bytes X Z Y (big-endian) in ONE read, no status poll.
        EXPECT_CALL(bus, read_registers(0x03, SpanOfSize(6)))
            .WillOnce(FillRegisters({0x01, 0x00, 0xff, 0x00, 0x00, 0x20}))
            .WillOnce(FillRegisters({0xf0, 0x00, 0x00, 0x00, 0x00, 0x00}));
    }
    const Schedule schedule = chip->configure(MeasurementSettings{});
    EXPECT_EQ(schedule.period, 66'667us);
    EXPECT_GE(schedule.first_data, 3 * schedule.period) << "the old gain's data set is waited out";
    const std::optional<Measurement> m = chip->collect();
    ASSERT_TRUE(m);
    EXPECT_EQ(m->raw, (std::array<std::int16_t, 3>{256, 32, -256})) << "chip order X Z Y";
    EXPECT_EQ(m->gain_lsb_per_gauss, 1090);
    EXPECT_FALSE(m->saturated);
    const std::optional<Measurement> overflow = chip->collect();
    ASSERT_TRUE(overflow);
    EXPECT_TRUE(overflow->saturated) << "-4096 on X";
    EXPECT_TRUE(std::isnan(overflow->counts.x()));
    EXPECT_EQ(chip->read_temperature(), std::nullopt) << "the HMC5883L has no temperature sensor";
}

// Configure, read twice, configure again, read: read() sleeps until the first data set worth
// reading after each configure (the old settings' is waited out), a period between readings.
void expect_first_data_waited_out_after_each_configure(Magnetometer& chip) {
    std::vector<std::chrono::microseconds> sleeps;
    const Magnetometer::Sleeper record = [&](std::chrono::microseconds d) { sleeps.push_back(d); };
    const Schedule schedule = chip.configure(MeasurementSettings{});
    ASSERT_NE(schedule.first_data, schedule.period) << "else the test could not tell them apart";
    chip.read(record);
    chip.read(record);
    chip.configure(MeasurementSettings{});
    chip.read(record);
    EXPECT_EQ(sleeps, (std::vector<std::chrono::microseconds>{schedule.first_data, schedule.period, schedule.first_data}));
}

TEST_F(ChipTraffic, ReadWaitsOutTheFirstDataSetAfterEveryConfigureAndAPeriodBetween) {
    EXPECT_CALL(bus, read_registers(0x0A, SpanOfSize(3))).WillOnce(FillRegisters({'H', '4', '3'}));
    std::unique_ptr<Magnetometer> chip = probe_chip(ChipModel::Hmc5883l, bus, 0x1e, nullptr);
    ASSERT_NE(chip, nullptr);
    EXPECT_CALL(bus, write_register(_, _)).Times(6);
    EXPECT_CALL(bus, read_registers(0x03, SpanOfSize(6))).Times(3).WillRepeatedly(FillRegisters({0, 1, 0, 2, 0, 3}));
    expect_first_data_waited_out_after_each_configure(*chip);
}

// A chip that keeps saying "nothing new" (the QMC5883L's DRDY clear) gets twelve more quarter
// periods, then an error that says how long it waited in all.
TEST_F(ChipTraffic, AChipWithNothingNewAfterTwelveQuarterPeriodsIsAnErrorNamingTheWait) {
    EXPECT_CALL(bus, read_registers(0x09, SpanOfSize(5))).WillOnce(FillRegisters({0x00, 0x00, 0x00, 0x01, 0xff}));
    std::unique_ptr<Magnetometer> chip = probe_chip(ChipModel::Qmc5883l, bus, 0x0d, nullptr);
    ASSERT_NE(chip, nullptr);
    EXPECT_CALL(bus, write_register(_, _)).Times(3);
    EXPECT_CALL(bus, read_registers(0x00, SpanOfSize(7)));
    EXPECT_CALL(bus, read_registers(0x06, SpanOfSize(7))).Times(12).WillRepeatedly(FillRegisters({0, 0, 0, 0, 0, 0, 0}));
    const Schedule schedule = chip->configure(MeasurementSettings{});
    ASSERT_EQ(schedule.period, 20'000us);
    std::vector<std::chrono::microseconds> sleeps;
    EXPECT_THAT([&] { chip->read([&](std::chrono::microseconds d) { sleeps.push_back(d); }); },
                ::testing::ThrowsMessage<Error>(HasSubstr("had no new data after 80 ms")))
        << "a period and twelve quarter periods of 20 ms";
    ASSERT_EQ(sleeps.size(), 13u);
    EXPECT_EQ(sleeps.front(), schedule.first_data);
    EXPECT_EQ(sleeps.back(), 5'000us);
}

// The same for the QMC5883L.
TEST_F(ChipTraffic, TheQmcTooWaitsOutTheFirstDataSetAfterEveryConfigure) {
    EXPECT_CALL(bus, read_registers(0x09, SpanOfSize(5))).WillOnce(FillRegisters({0x00, 0x00, 0x00, 0x01, 0xff}));
    std::unique_ptr<Magnetometer> chip = probe_chip(ChipModel::Qmc5883l, bus, 0x0d, nullptr);
    ASSERT_NE(chip, nullptr);
    EXPECT_CALL(bus, write_register(_, _)).Times(6);
    EXPECT_CALL(bus, read_registers(0x00, SpanOfSize(7))).Times(2);
    EXPECT_CALL(bus, read_registers(0x06, SpanOfSize(7))).Times(3).WillRepeatedly(FillRegisters({0x01, 1, 0, 2, 0, 3, 0}));
    expect_first_data_waited_out_after_each_configure(*chip);
}

TEST_F(ChipTraffic, HmcReadBackIsOneThreeByteRead) {
    EXPECT_CALL(bus, read_registers(0x0A, SpanOfSize(3))).WillOnce(FillRegisters({'H', '4', '3'}));
    auto chip = probe_chip(ChipModel::Hmc5883l, bus, 0x1e, nullptr);
    EXPECT_CALL(bus, write_register(_, _)).Times(3);
    chip->configure(MeasurementSettings{});
    EXPECT_CALL(bus, read_registers(0x00, SpanOfSize(3)))
        .WillOnce(FillRegisters({0x70, 0x20, 0x00}))
        .WillOnce(FillRegisters({0x10, 0x20, 0x03}));
    EXPECT_EQ(chip->check_configuration(), "");
    EXPECT_EQ(chip->check_configuration(),
              "the HMC5883L's configuration reads back CRA 0x10 CRB 0x20 mode 0x03, configured 0x70 0x20 0x00 (the "
              "power-on defaults: the chip was reset)");
}

TEST_F(ChipTraffic, QmcProbeConfigureThenOneSevenByteReadFromTheStatusPerSample) {
    // Probe: 0x09..0x0D in one read, nothing written.
    EXPECT_CALL(bus, read_registers(0x09, SpanOfSize(5))).WillOnce(FillRegisters({0x00, 0x00, 0x00, 0x01, 0xff}));
    std::unique_ptr<Magnetometer> chip = probe_chip(ChipModel::Qmc5883l, bus, 0x0d, nullptr);
    ASSERT_NE(chip, nullptr);
    {
        InSequence order;
        EXPECT_CALL(bus, write_register(0x0A, 0x40));  // ROL_PNT: a read from 0x06 wraps to 0x00
        EXPECT_CALL(bus, write_register(0x0B, 0x01));  // SET/RESET period, as recommended
        EXPECT_CALL(bus, write_register(0x09, 0x05));  // OSR 512, 2 G, 50 Hz, continuous
        EXPECT_CALL(bus, read_registers(0x00, SpanOfSize(7)));  // drains the old settings' data set
        // Each sample: status FIRST, then X Y Z little-endian, in ONE read.
        EXPECT_CALL(bus, read_registers(0x06, SpanOfSize(7)))
            .WillOnce(FillRegisters({0x01, 0x10, 0x27, 0xf0, 0xd8, 0x00, 0x80}))  // DRDY; 10000, -10000, -32768
            .WillOnce(FillRegisters({0x00, 0, 0, 0, 0, 0, 0}))                     // nothing new
            .WillOnce(FillRegisters({0x05, 1, 0, 2, 0, 3, 0}));                    // DRDY and DOR
    }
    const Schedule schedule = chip->configure(MeasurementSettings{});  // 15 Hz: the 50 Hz output
    EXPECT_EQ(schedule.period, 20'000us);
    const std::optional<Measurement> m = chip->collect();
    ASSERT_TRUE(m);
    EXPECT_EQ(m->raw, (std::array<std::int16_t, 3>{10000, -10000, -32768}));
    EXPECT_EQ(m->gain_lsb_per_gauss, 12000);
    EXPECT_TRUE(m->saturated) << "Z on the -32768 rail";
    EXPECT_EQ(chip->collect(), std::nullopt) << "DRDY clear: nothing new, and nothing waited for";
    const std::optional<Measurement> skipped = chip->collect();
    ASSERT_TRUE(skipped);
    EXPECT_TRUE(skipped->data_skipped);
    EXPECT_EQ(skipped->raw, (std::array<std::int16_t, 3>{1, 2, 3}));
}

TEST_F(ChipTraffic, QmcTemperatureAndReadBack) {
    EXPECT_CALL(bus, read_registers(0x09, SpanOfSize(5))).WillOnce(FillRegisters({0x00, 0x00, 0x00, 0x01, 0xff}));
    auto chip = probe_chip(ChipModel::Qmc5883l, bus, 0x0d, nullptr);
    EXPECT_CALL(bus, write_register(_, _)).Times(3);
    EXPECT_CALL(bus, read_registers(0x00, SpanOfSize(7)));
    MeasurementSettings fast;
    fast.sample_rate_hz = 150;
    fast.gain_lsb_per_gauss = 3000;
    fast.oversampling = 64;
    chip->configure(fast);
    EXPECT_CALL(bus, read_registers(0x07, SpanOfSize(2))).WillOnce(FillRegisters({0xc4, 0x09}));  // 2500
    EXPECT_DOUBLE_EQ(chip->read_temperature()->relative_c, 25.0);
    EXPECT_CALL(bus, read_registers(0x09, SpanOfSize(5)))
        .WillOnce(FillRegisters({0xdd, 0x40, 0x01, 0x01, 0xff}))  // OSR 64, 8 G, 200 Hz, continuous
        .WillOnce(FillRegisters({0x00, 0x00, 0x00, 0x01, 0xff}));
    EXPECT_EQ(chip->check_configuration(), "");
    const std::string mismatch = chip->check_configuration();
    EXPECT_THAT(mismatch, HasSubstr("control 1 0x00 control 2 0x00"));
    EXPECT_THAT(mismatch, HasSubstr("the chip was reset"));
}

TEST(ChipValidation, EachChipNamesItsOwnAllowedValues) {
    MeasurementSettings s;
    s.gain_lsb_per_gauss = 12000;
    EXPECT_NO_THROW(validate_settings(ChipModel::Qmc5883l, s));
    try {
        validate_settings(ChipModel::Hmc5883l, s);
        FAIL();
    } catch (const Error& e) {
        EXPECT_STREQ(e.what(), "the HMC5883L has no gain 12000 LSB/gauss: choose one of 1370 1090 820 660 440 390 330 230");
    }
    MeasurementSettings fast;
    fast.sample_rate_hz = 200;
    EXPECT_NO_THROW(validate_settings(ChipModel::Qmc5883l, fast));
    EXPECT_THROW(validate_settings(ChipModel::Hmc5883l, fast), Error);
    EXPECT_EQ(max_sample_rate_hz(ChipModel::Hmc5883l), 75);
    EXPECT_EQ(max_sample_rate_hz(ChipModel::Qmc5883l), 200);
}

TEST(ChipProbeOrder, AutoIsTheHmcsAddressThenTheQmcs) {
    using Order = std::vector<std::pair<ChipModel, std::uint8_t>>;
    EXPECT_EQ(probe_order({}), (Order{{ChipModel::Hmc5883l, 0x1e}, {ChipModel::Qmc5883l, 0x0d}}));
    EXPECT_EQ(probe_order({.model = ChipModel::Qmc5883l, .address = std::nullopt}), (Order{{ChipModel::Qmc5883l, 0x0d}}));
    EXPECT_EQ(probe_order({.model = std::nullopt, .address = 0x0e}),
              (Order{{ChipModel::Hmc5883l, 0x0e}, {ChipModel::Qmc5883l, 0x0e}}));
    EXPECT_EQ(describe_choice({.model = ChipModel::Qmc5883l, .address = 0x0e}), "QMC5883L at 0x0e");
}

// The self-test on the simulated chip: a bus failure halfway through (during the bias
// readings) still leaves the chip configured as before.
TEST(ChipSelfTest, AFailureHalfwayRestoresThePreviousConfiguration) {
    std::chrono::nanoseconds now{0};
    auto board = std::make_shared<sim::SimBoard>(sim::SensorModel({50, 65}, {}, 1090, 3), [&] { return now; },
                                                 ChipModel::Hmc5883l, "test board");
    auto device = board->open(0x1e);
    auto hmc = Hmc5883l::probe(*device, [&](std::chrono::microseconds d) { now += d; });
    ASSERT_TRUE(hmc);
    Hmc5883lMagnetometer chip(std::move(*hmc), 0x1e);
    MeasurementSettings settings;
    settings.gain_lsb_per_gauss = 820;
    settings.averaging = 2;
    settings.sample_rate_hz = 30;
    chip.configure(settings);
    const std::array<std::uint8_t, 3> before{board->hmc().peek(0x00), board->hmc().peek(0x01), board->hmc().peek(0x02)};
    EXPECT_EQ(before, (std::array<std::uint8_t, 3>{0x34, 0x40, 0x00})) << "2x, 30 Hz; GN=2; continuous";
    // A few transactions in: the bias is on, the gain is the self-test's; then the bus fails.
    int transactions = 0;
    board->set_before_transaction([&] {
        if (++transactions == 6) board->hmc().fail_next(1, EIO);
    });
    EXPECT_THROW(chip.self_test(), i2c::BusError);
    const std::array<std::uint8_t, 3> after{board->hmc().peek(0x00), board->hmc().peek(0x01), board->hmc().peek(0x02)};
    EXPECT_EQ(after, before) << "the previous configuration is back";
    // And a passing self-test restores it too.
    board->set_before_transaction({});
    const std::optional<SelfTestReport> report = chip.self_test();
    ASSERT_TRUE(report);
    EXPECT_TRUE(report->passed) << report->summary;
    EXPECT_THAT(report->details, HasSubstr("axis  positive  negative"));
    // The limits line, the heading, then one row per axis, X first.
    const std::vector<std::string_view> rows = split_lines(report->details);
    ASSERT_EQ(rows.size(), 5u) << report->details;
    EXPECT_THAT(std::string(rows[2]), StartsWith("   X "));
    EXPECT_THAT(std::string(rows[3]), StartsWith("   Y "));
    EXPECT_THAT(std::string(rows[4]), StartsWith("   Z "));
    EXPECT_EQ((std::array<std::uint8_t, 3>{board->hmc().peek(0x00), board->hmc().peek(0x01), board->hmc().peek(0x02)}),
              before);
}

// Nothing acknowledging at either chip's address: a bus error (its errno kept) that says what
// each address did, in the order tried.
TEST(SensorFind, NothingAcknowledgingIsABusErrorSayingWhatEachAddressDid) {
    const DeviceOpener silent = [](std::uint8_t address) -> std::unique_ptr<i2c::Device> {
        throw i2c::BusError(fmt::format("no ack at {:#04x}", address), EREMOTEIO);
    };
    try {
        Sensor::find(silent, {});
        FAIL() << "found a sensor on a silent bus";
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
        EXPECT_STREQ(error.what(), "no supported magnetometer found (Chip=auto); tried HMC5883L at 0x1e: no ack at "
                                   "0x1e; QMC5883L at 0x0d: no ack at 0x0d");
    }
}

// Something answers at both addresses but is neither chip: not a bus error, and the words say
// what each read instead of its identity.
TEST(SensorFind, ChipsThatAnswerWronglyAreAnErrorNamingWhatEachRead) {
    const DeviceOpener zeros = [](std::uint8_t) -> std::unique_ptr<i2c::Device> {
        auto device = std::make_unique<::testing::NiceMock<MockI2cDevice>>();
        ON_CALL(*device, read_registers(_, _)).WillByDefault([](std::uint8_t, std::span<std::uint8_t> out) {
            std::fill(out.begin(), out.end(), std::uint8_t{0});
        });
        return device;
    };
    try {
        Sensor::find(zeros, {});
        FAIL() << "took zeros for a magnetometer";
    } catch (const i2c::BusError& error) {
        FAIL() << "a bus error for chips that answered: " << error.what();
    } catch (const Error& error) {
        EXPECT_THAT(error.what(), HasSubstr("tried HMC5883L at 0x1e: no HMC5883L on mock bus address 0x1e: "
                                            "identification registers 0x0a..0x0c read 00 00 00"));
        EXPECT_THAT(error.what(), HasSubstr("; QMC5883L at 0x0d: "));
        EXPECT_THAT(std::string(error.what()), ::testing::Not(::testing::EndsWith("at 0x0d: ")))
            << "the QMC's words are there too";
    }
}

TEST(ChipSelfTest, TheQmcHasNone) {
    std::chrono::nanoseconds now{0};
    auto board = std::make_shared<sim::SimBoard>(sim::SensorModel({50, 65}, {}, 1090, 3), [&] { return now; },
                                                 ChipModel::Qmc5883l, "test board");
    Sensor sensor = Sensor::find([&](std::uint8_t address) { return board->open(address); }, {});
    EXPECT_EQ(sensor.model(), ChipModel::Qmc5883l);
    EXPECT_EQ(sensor.chip().self_test(), std::nullopt);
}

}  // namespace
}  // namespace magcald::chip
