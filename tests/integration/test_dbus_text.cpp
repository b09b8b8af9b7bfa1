// Issue #22, round 3: what reaches the bus. D-Bus strings must be well-formed UTF-8, and sd-bus
// drops a whole message holding any other: a reply that never comes, a property no one can
// read, a signal lost. Also: a calibration is recorded only with a gain a reading came with.
#include "dbus_harness.hpp"

#include "magcald/core/calibration_file.hpp"
#include "magcald/core/text.hpp"
#include "magcald/io/calibration_store.hpp"
#include "magcald/service/dbus_object.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <string>

namespace magcald::testing {
namespace {

using namespace std::chrono_literals;
using ::testing::AnyOf;
using ::testing::HasSubstr;
using ::testing::Not;

using service::kBusName;
using service::kInterface;
using service::kObjectPath;

struct CallError {
    sd_bus_error error = SD_BUS_ERROR_NULL;
    ~CallError() { sd_bus_error_free(&error); }
    std::string name() const { return error.name ? error.name : ""; }
    std::string message() const { return error.message ? error.message : ""; }
};

// ReloadCalibration with a 5 s timeout (not sd-bus's 25 s): a daemon that sends no reply
// shows as org.freedesktop.DBus.Error.Timeout (or NoReply) here.
std::string reload_calibration(Client& client, std::string& message) {
    sd_bus_message* raw = nullptr;
    if (sd_bus_message_new_method_call(client.bus(), &raw, kBusName, kObjectPath, kInterface, "ReloadCalibration") < 0)
        throw std::runtime_error("new ReloadCalibration");
    service::MessagePtr call(raw);
    CallError error;
    sd_bus_message* reply_raw = nullptr;
    sd_bus_call(client.bus(), call.get(), 5'000'000, &error.error, &reply_raw);
    service::MessagePtr reply(reply_raw);
    message = error.message();
    return error.name();
}

// Properties.GetAll of the interface, the string ones by name; throws with the error if the
// call fails.
std::map<std::string, std::string> get_all_strings(Client& client) {
    CallError error;
    sd_bus_message* raw = nullptr;
    const int r = sd_bus_call_method(client.bus(), kBusName, kObjectPath, "org.freedesktop.DBus.Properties", "GetAll",
                                     &error.error, &raw, "s", kInterface);
    service::MessagePtr reply(raw);
    if (r < 0) throw std::runtime_error("GetAll failed: " + error.name() + ": " + error.message());
    std::map<std::string, std::string> strings;
    int k = sd_bus_message_enter_container(reply.get(), 'a', "{sv}");
    while (k > 0 && (k = sd_bus_message_enter_container(reply.get(), 'e', "sv")) > 0) {
        const char* name = nullptr;
        char type = 0;
        const char* contents = nullptr;
        if (sd_bus_message_read(reply.get(), "s", &name) < 0) throw std::runtime_error("GetAll: a name");
        if (sd_bus_message_peek_type(reply.get(), &type, &contents) < 0) throw std::runtime_error("GetAll: a type");
        if (std::string(contents) == "s") {
            const char* value = nullptr;
            if (sd_bus_message_read(reply.get(), "v", "s", &value) < 0) throw std::runtime_error("GetAll: a string");
            strings[name] = value;
        } else if (sd_bus_message_skip(reply.get(), "v") < 0) {
            throw std::runtime_error("GetAll: skip");
        }
        if (sd_bus_message_exit_container(reply.get()) < 0) throw std::runtime_error("GetAll: exit entry");
    }
    if (k < 0) throw std::runtime_error("GetAll: unreadable reply");
    return strings;
}

// A calibration file whose Method is two bytes that are no UTF-8: the parse error quotes them,
// and the error reply holding that text could not be sent: ReloadCalibration got no reply at
// all and nothing was logged.
TEST(DbusText, ACalibrationFileNotInUtf8IsRefusedWithAReplyNamingTheBytes) {
    DaemonFixture f;
    Calibration cal;
    cal.method = CalibrationMethod::Seed;
    std::string text = format_calibration(cal);
    const auto at = text.find("Method=seed");
    ASSERT_NE(at, std::string::npos) << text;
    text.replace(at, std::string("Method=seed").size(), "Method=\xff\xfe");
    write_text(f.calibration_path(), text);

    std::string message;
    EXPECT_EQ(reload_calibration(f.client(), message), "org.freedesktop.DBus.Error.Failed");
    EXPECT_THAT(message, HasSubstr("unknown method '\\xff\\xfe'"));
    EXPECT_THAT(message, HasSubstr(f.calibration_path()));
    EXPECT_TRUE(is_valid_utf8(message));
    EXPECT_EQ(f.client().get_string("State"), "running") << "still serving";
}

// A Device= path holding the byte 0xff: Device, StateDetail and every GetAll failed with
// InvalidArgs, and the PropertiesChanged carrying State=no-device was dropped.
TEST(DbusText, ADevicePathNotInUtf8IsShownEscapedAndEveryPropertyReads) {
    DaemonOptions options = sim_options("[Sensor]\nDevice=/dev/i2c-magcald-test-\xff-missing\n");
    options.device = "";  // the config's Device=, not --device
    options.wait_running = false;
    DaemonFixture f(options);
    ASSERT_TRUE(f.wait_for_state("no-device", 5s)) << f.daemon_log();

    EXPECT_EQ(f.client().get_string("Device"), "/dev/i2c-magcald-test-\\xff-missing");
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("/dev/i2c-magcald-test-\\xff-missing"));
    const auto all = get_all_strings(f.client());
    ASSERT_TRUE(all.contains("Device"));
    EXPECT_EQ(all.at("Device"), "/dev/i2c-magcald-test-\\xff-missing");
    EXPECT_EQ(all.at("State"), "no-device");
    for (const auto& [name, value] : all) EXPECT_TRUE(is_valid_utf8(value)) << name;

    // ReadRaw's timeout reply quotes StateDetail (and so the path): it comes, escaped.
    std::string message;
    EXPECT_EQ(f.client().read_raw(1, nullptr, &message, 10'000'000), "org.magcald.Magnetometer1.Error.Timeout");
    EXPECT_THAT(message, HasSubstr("\\xff"));
    EXPECT_THAT(f.daemon_log(), Not(HasSubstr("cannot emit PropertiesChanged"))) << "the State signal went out";
}

// Chip=qmc5883l fixed and no device: SetCalibration was taken and the file recorded
// Chip=QMC5883L with Gain=1090, the HMC5883L's default (no QMC5883L has it), so `magcald
// apply` scaled the field about 11 times too large. Refused until a reading gives the gain.
TEST(DbusText, SetCalibrationIsRefusedUntilAChipWasReadEvenWithChipFixed) {
    DaemonOptions options = sim_options("[Sensor]\nChip=qmc5883l\n");
    options.device = "/dev/i2c-magcald-test-missing";
    options.wait_running = false;
    DaemonFixture f(options);
    ASSERT_TRUE(f.wait_for_state("no-device", 5s)) << f.daemon_log();
    std::string message;
    EXPECT_EQ(f.client().set_calibration({1, 0, 0, 0, 1, 0, 0, 0, 1}, {1, 2, 3}, "seed", &message),
              "org.freedesktop.DBus.Error.Failed");
    EXPECT_THAT(message, HasSubstr("wait until State is running"));
    EXPECT_FALSE(exists(f.calibration_path())) << "nothing recorded";
    EXPECT_FALSE(f.client().get_bool("Calibrated"));
}

// The same chip, found and read: the calibration is taken, with the QMC5883L's own gain.
TEST(DbusText, SetCalibrationOnAReadQmc5883lRecordsItsOwnGain) {
    DaemonFixture f(sim_options("[Sensor]\nChip=qmc5883l\n", {"chip qmc5883l"}));
    ASSERT_EQ(f.client().get_string("Chip"), "QMC5883L");
    ASSERT_TRUE(wait_for_fresh_sample(f.client(), 5s));
    std::string message;
    ASSERT_EQ(f.client().set_calibration({1, 0, 0, 0, 1, 0, 0, 0, 1}, {1, 2, 3}, "seed", &message), "") << message;
    const Calibration saved = io::load_calibration(f.calibration_path());
    EXPECT_EQ(saved.chip, ChipModel::Qmc5883l);
    EXPECT_THAT(saved.gain_lsb_per_gauss, AnyOf(12000.0, 3000.0)) << "the QMC5883L's 2 G or 8 G range";
}

}  // namespace
}  // namespace magcald::testing
