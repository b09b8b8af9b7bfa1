// `magcald selftest`: the datasheet's positive/negative bias self-test, PASS or FAIL.
#include "magcald/chip/sensor.hpp"
#include "magcald/cli/commands.hpp"
#include "magcald/cli/options.hpp"
#include "magcald/core/error.hpp"

#include <fmt/core.h>

#include <cmath>
#include <memory>

namespace magcald::cli {
namespace {

// One chip's report, under its name when there are two; false when it failed.
bool print_report(const std::string& chip, const chip::SelfTestReport& report, bool named) {
    if (named) fmt::print("{}:\n", chip);
    fmt::print("{}", report.details);
    fmt::print("{}: {}\n", report.passed ? "PASS" : "FAIL", report.summary);
    return report.passed;
}

void run_selftest(const DeviceOptions& options) {
    chip::Sensor sensor = open_sensor(options);
    chip::Magnetometer& chip = sensor.chip();
    chip.configure(chip::MeasurementSettings{});
    const std::optional<chip::SelfTestReport> report = chip.self_test();
    // The accelerometer beside it (an MPU6050 or ADXL345 on the same board) has its own test.
    std::optional<chip::AccelSensor> accel = open_accelerometer(options, 100);
    const std::optional<chip::SelfTestReport> accel_report =
        accel ? accel->chip().self_test() : std::optional<chip::SelfTestReport>();
    const std::string no_self_test = fmt::format(
        "the {} on {} has no self-test (its datasheet gives no bias field); `magcald read` shows whether it measures",
        chip_name(sensor.model()), sensor.description());
    if (!report && !accel_report) throw Error(no_self_test);
    bool passed = true;
    if (report)
        passed = print_report(std::string(chip_name(sensor.model())), *report, accel_report.has_value());
    else
        fmt::print("{}: {}\n", chip_name(sensor.model()), no_self_test);
    if (accel_report) passed = print_report(std::string(accel_name(accel->model())), *accel_report, true) && passed;
    // A failed test is a verdict, not an error: already printed, so exit 1 without another message.
    if (!passed) throw CLI::RuntimeError(1);
}

}  // namespace

void add_selftest_command(CLI::App& app) {
    auto options = std::make_shared<DeviceOptions>();
    CLI::App* command = app.add_subcommand(
        "selftest", "Run the chip's bias self-test (and the accelerometer's, when the board has one) against the "
                    "datasheet limits; exit 0 on PASS, 1 on FAIL");
    add_device_options(*command, *options);
    command->callback([options] { run_selftest(*options); });
}

}  // namespace magcald::cli
