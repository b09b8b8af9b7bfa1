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

void run_selftest(const DeviceOptions& options) {
    chip::Sensor sensor = open_sensor(options);
    chip::Magnetometer& chip = sensor.chip();
    chip.configure(chip::MeasurementSettings{});
    const std::optional<chip::SelfTestReport> report = chip.self_test();
    if (!report)
        throw Error(fmt::format("the {} on {} has no self-test (its datasheet gives no bias field); `magcald read` "
                                "shows whether it measures",
                                chip_name(sensor.model()), sensor.description()));
    fmt::print("{}", report->details);
    fmt::print("{}: {}\n", report->passed ? "PASS" : "FAIL", report->summary);
    // A failed test is a verdict, not an error: already printed, so exit 1 without another message.
    if (!report->passed) throw CLI::RuntimeError(1);
}

}  // namespace

void add_selftest_command(CLI::App& app) {
    auto options = std::make_shared<DeviceOptions>();
    CLI::App* command = app.add_subcommand(
        "selftest", "Run the chip's bias self-test against the datasheet limits; exit 0 on PASS, 1 on FAIL");
    add_device_options(*command, *options);
    command->callback([options] { run_selftest(*options); });
}

}  // namespace magcald::cli
