// How long a person's free rotation takes in `magcald calibrate`, with and without the map's
// "next:" turn: simulated people (sim::GuidedHand: 60 deg/s towards a pose, 45 deg/s round
// about the vertical once there, the screen re-read every 1.5 s) on simulated sensors, at
// 75 readings a second, until the free rotation ends by itself (85 % of the sphere and a good
// fit). "Wandering" is the same hand turning towards poses of its own choosing, as a person
// does who is told only "turn it in every direction". A program, not a test: the figures go to
// docs/calibration.md ("Calibrating", the free rotation's time).
// Usage: magcald_free_rotation_guidance [people per case, default 40]
#include "magcald/cli/calibrate_procedure.hpp"
#include "magcald/cli/calibrate_terminal.hpp"
#include "magcald/sim/guided_hand.hpp"
#include "magcald/sim/sensor_model.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cstdlib>
#include <random>
#include <vector>

namespace {

using namespace magcald;
using namespace magcald::cli;

constexpr double kRateHz = 75.0;
constexpr int kRereadReadings = 112;  // 1.5 s
constexpr int kLimitReadings = 300 * 75;

struct Run {
    double seconds = -1.0;  // -1: not done in kLimitReadings
    double coverage = 0.0;
};

Run run_person(std::uint64_t seed, double dip_deg, bool guided, bool place_known) {
    std::mt19937_64 rng(seed);
    sim::SensorModel model(sim::WorldField{50.0, dip_deg}, sim::random_sensor(sim::RandomSensorSpec{}, rng), 1090.0, seed);
    // Each person starts from their own pose, the sensor roughly level in the hand.
    std::uniform_real_distribution<double> heading(-180.0, 180.0);
    sim::GuidedHand hand(sim::GuidedHandOptions{}, seed * 7 + 1, sim::level_orientation(heading(rng)));
    ProcedureOptions options;
    options.method = CalibrationMethod::Ellipsoid;
    if (place_known) {
        options.expected_field_ut = 50.0;
        options.expected_inclination_deg = dip_deg;
    }
    Procedure procedure(options);
    procedure.press(Key::Take);
    for (int i = 0; i < kLimitReadings; ++i) {
        if (guided && i % kRereadReadings == 0) {
            const auto region = procedure.free_next_turn();
            hand.aim(region ? std::optional(turn_aim(region->direction, procedure.free_dip_deg())) : std::nullopt);
        }
        model.set_orientation(hand.next());
        procedure.feed({model.sample_counts(), false, std::nullopt});
        if (procedure.phase() == Phase::Review) return {(i + 1) / kRateHz, procedure.free_coverage()};
    }
    return {-1.0, procedure.free_coverage()};
}

double percentile(std::vector<double> v, double p) {
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(std::min<double>(v.size() - 1, p * (v.size() - 1) + 0.5))];
}

}  // namespace

int main(int argc, char** argv) {
    const int people = argc > 1 ? std::max(1, std::atoi(argv[1])) : 40;
    fmt::print("free rotation until it ends by itself, {} people a case, 75 readings/s (seconds; unfinished: "
               "not done in {} s)\n",
               people, kLimitReadings / 75);
    fmt::print("{:<10} {:>6} {:>6} {:>8} {:>6} {:>6} {:>6} {:>11}\n", "hand", "dip", "place", "median", "p90", "max",
               "unfin", "coverage");
    for (const bool guided : {true, false}) {
        for (const double dip : {65.0, -65.0, 20.0}) {
            for (const bool place : {false, true}) {
                std::vector<double> done, coverage;
                int unfinished = 0;
                for (int p = 0; p < people; ++p) {
                    const Run run = run_person(1000 + static_cast<std::uint64_t>(p), dip, guided, place);
                    coverage.push_back(run.coverage);
                    if (run.seconds < 0) { ++unfinished; if (std::getenv("SHOW")) fmt::print("  unfinished seed {} coverage {:.2f}\n", 1000 + p, run.coverage); }
                    else done.push_back(run.seconds);
                }
                if (done.empty()) done.push_back(-1.0);
                fmt::print("{:<10} {:>6.0f} {:>6} {:>8.0f} {:>6.0f} {:>6.0f} {:>6} {:>10.0f}%\n",
                           guided ? "guided" : "wandering", dip, place ? "known" : "no", percentile(done, 0.5),
                           percentile(done, 0.9), percentile(done, 1.0), unfinished, 100.0 * percentile(coverage, 0.5));
            }
        }
    }
}
