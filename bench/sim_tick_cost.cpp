// What the in-process simulator costs the daemon on `--device sim:gy87` (a benchmark, not a
// test; bench/gyro_floor.sh runs it). The daemon's CPU time on a simulated board includes the
// register-level chips and their physical model, run inside its own process on every
// transaction; on real hardware each of those transactions is an ioctl on /dev/i2c-N instead.
// This program runs the daemon's device path exactly as Daemon::tick does (the AccelSupervisor's
// tick, then the SensorSupervisor's: the same drivers, the same transactions, the same config
// file) over the same demo board, on a simulated clock advanced one tick period per tick, and
// times the part spent inside the simulator's devices (each transaction, timed at the i2c::Device
// boundary) apart from the whole path (the supervisors and drivers around it).
//
// Usage: magcald_sim_tick_cost [--paced] CONFIG [SECONDS=30] [REPEATS=5]
//   --paced: the ticks at the config's SampleRate in real time, sleeping in between as the
//   daemon does, so the caches are as cold at each tick as in the daemon (the simulator then
//   costs several times what it costs in a tight loop); without it the ticks run back to back.
//   CONFIG: a magcald.conf ([Sensor] SampleRate=, [Gyroscope] Enabled= / Rate=, ...);
//   its Device= is ignored: the board is a GY-87 (an MPU6050 with the magnetometer behind its
//   bypass) carrying MAGCALD_SIM_CHIP's magnetometer (hmc5883l or qmc5883l, default hmc5883l).
// Prints one line: ns per tick inside the simulator and for the whole device path (median of
// REPEATS windows of SECONDS simulated seconds each, after 10 simulated seconds of warm-up, run
// back to back),
// transactions and IMU frames per tick.
#include "magcald/core/chip_model.hpp"
#include "magcald/io/demo_sim.hpp"
#include "magcald/service/accel_supervisor.hpp"
#include "magcald/service/config.hpp"
#include "magcald/service/sensor_supervisor.hpp"
#include "magcald/sim/sim_board.hpp"

#include <time.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

using namespace magcald;

namespace {

using SteadyClock = std::chrono::steady_clock;

// Time spent inside the simulator's devices, and how many transactions.
struct SimTime {
    std::chrono::nanoseconds inside{0};
    long transactions = 0;
};

// Adds the time of a scope to a SimTime (also when the transaction throws: a NACK is a transaction too).
class TransactionTimer {
public:
    explicit TransactionTimer(SimTime& total) : total_(total), start_(SteadyClock::now()) {}
    ~TransactionTimer() {
        total_.inside += SteadyClock::now() - start_;
        ++total_.transactions;
    }
    TransactionTimer(const TransactionTimer&) = delete;
    TransactionTimer& operator=(const TransactionTimer&) = delete;

private:
    SimTime& total_;
    SteadyClock::time_point start_;
};

// A simulated device whose every transaction is timed.
class TimedDevice final : public i2c::Device {
public:
    TimedDevice(std::unique_ptr<i2c::Device> inner, SimTime& total) : inner_(std::move(inner)), total_(total) {}
    void write_register(std::uint8_t reg, std::uint8_t value) override {
        const TransactionTimer timer(total_);
        inner_->write_register(reg, value);
    }
    void read_registers(std::uint8_t first, std::span<std::uint8_t> out) override {
        const TransactionTimer timer(total_);
        inner_->read_registers(first, out);
    }
    void read_stream(std::uint8_t reg, std::span<std::uint8_t> out) override {
        const TransactionTimer timer(total_);
        inner_->read_stream(reg, out);
    }
    std::string description() const override { return inner_->description(); }

private:
    std::unique_ptr<i2c::Device> inner_;
    SimTime& total_;
};

// What the timer itself adds to one transaction (two clock reads), ns: subtracted from the
// simulator's share.
double timer_overhead_ns() {
    SimTime scratch;
    constexpr int kCalls = 200000;
    const auto start = SteadyClock::now();
    for (int i = 0; i < kCalls; ++i) const TransactionTimer timer(scratch);
    return std::chrono::duration<double, std::nano>(SteadyClock::now() - start).count() / kCalls;
}

double median(std::vector<double> values) {
    std::sort(values.begin(), values.end());
    const std::size_t n = values.size();
    return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

struct Window {
    double sim_ns_per_tick = 0;
    double path_ns_per_tick = 0;
    double transactions_per_tick = 0;
    double frames_per_tick = 0;
    long readings = 0;  // the magnetometer's data sets in the window
};

class DevicePath {
public:
    explicit DevicePath(const service::DaemonConfig& config)
        : now_(SteadyClock::now().time_since_epoch()),
          period_(std::chrono::nanoseconds(std::llround(1e9 / config.sample_rate_hz))) {
        io::DemoOptions options = io::demo_options_from_environment();
        options.clock = [this] { return now_; };
        const char* chip = std::getenv("MAGCALD_SIM_CHIP");
        const ChipModel model = chip && std::string(chip) == "qmc5883l" ? ChipModel::Qmc5883l : ChipModel::Hmc5883l;
        board_ = io::make_demo_board(options, sim::BoardSpec{model, AccelModel::Mpu6050, true});
        const chip::DeviceOpener opener = [this](std::uint8_t address) -> std::unique_ptr<i2c::Device> {
            return std::make_unique<TimedDevice>(board_->open(address), sim_);
        };
        sensor_ = std::make_unique<service::SensorSupervisor>(opener, config.chip_choice(), config.measurement_settings());
        accel_ = std::make_unique<service::AccelSupervisor>(opener, config.accel_choice, config.accel_settings(),
                                                            config.gyro_settings());
        sensor_->set_before_set_up([this] { accel_->open_bypass(); });
    }

    // Ticks for `seconds` of simulated time (paced: one period of real time apart); what the
    // window cost.
    Window run(double seconds, double overhead_ns, bool paced) {
        const long ticks = std::lround(seconds * 1e9 / static_cast<double>(period_.count()));
        const SimTime before = sim_;
        long frames = 0, readings = 0;
        std::chrono::nanoseconds path{0};
        timespec deadline{};
        clock_gettime(CLOCK_MONOTONIC, &deadline);
        for (long t = 0; t < ticks; ++t) {
            if (paced) sleep_one_period(deadline);
            now_ += period_;
            const std::uint64_t now_usec = static_cast<std::uint64_t>(now_.count() / 1000);
            const auto start = SteadyClock::now();
            const service::AccelEvent accel = accel_->tick(now_usec);
            const service::SensorEvent sensor = sensor_->tick(now_usec);
            path += SteadyClock::now() - start;
            frames += static_cast<long>(accel.frames.size());
            readings += sensor.kind == service::SensorEvent::Kind::Reading ? 1 : 0;
        }
        const long transactions = sim_.transactions - before.transactions;
        const double inside = static_cast<double>((sim_.inside - before.inside).count()) - overhead_ns * static_cast<double>(transactions);
        const auto n = static_cast<double>(ticks);
        return {.sim_ns_per_tick = inside / n,
                .path_ns_per_tick = (static_cast<double>(path.count()) - overhead_ns * static_cast<double>(transactions)) / n,
                .transactions_per_tick = static_cast<double>(transactions) / n,
                .frames_per_tick = static_cast<double>(frames) / n,
                .readings = readings};
    }

private:
    // Until one period after the last deadline (absolute, so the ticks do not drift).
    void sleep_one_period(timespec& deadline) const {
        constexpr long kBillion = 1'000'000'000;
        const long long next = static_cast<long long>(deadline.tv_nsec) + period_.count();
        deadline.tv_sec += static_cast<time_t>(next / kBillion);
        deadline.tv_nsec = static_cast<long>(next % kBillion);
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
        }
    }

    std::chrono::nanoseconds now_;
    std::chrono::nanoseconds period_;
    SimTime sim_;
    std::shared_ptr<sim::SimBoard> board_;
    std::unique_ptr<service::SensorSupervisor> sensor_;
    std::unique_ptr<service::AccelSupervisor> accel_;
};

}  // namespace

int main(int argc, char** argv) {
    const bool paced = argc > 1 && std::string(argv[1]) == "--paced";
    if (paced) --argc, ++argv;
    if (argc < 2 || argc > 4) {
        (void)std::fprintf(stderr, "usage: magcald_sim_tick_cost [--paced] CONFIG [SECONDS=30] [REPEATS=5]\n");
        return 2;
    }
    const double seconds = argc > 2 ? std::strtod(argv[2], nullptr) : 30.0;
    const long repeats = argc > 3 ? std::strtol(argv[3], nullptr, 10) : 5;
    if (!(seconds >= 1.0) || repeats < 1) {
        (void)std::fprintf(stderr, "magcald_sim_tick_cost: SECONDS must be at least 1 and REPEATS at least 1\n");
        return 2;
    }
    try {
        const service::DaemonConfig config = service::load_config(argv[1], false);
        const double overhead = timer_overhead_ns();
        DevicePath path(config);
        const Window warm = path.run(10.0, overhead, false);  // set-up, the bypass, the first data sets
        if (warm.readings == 0) {
            (void)std::fprintf(stderr, "magcald_sim_tick_cost: no magnetometer reading in 10 simulated seconds\n");
            return 1;
        }
        std::vector<double> sim, whole, transactions, frames;
        for (long r = 0; r < repeats; ++r) {
            const Window w = path.run(seconds, overhead, paced);
            sim.push_back(w.sim_ns_per_tick);
            whole.push_back(w.path_ns_per_tick);
            transactions.push_back(w.transactions_per_tick);
            frames.push_back(w.frames_per_tick);
        }
        std::printf("sim_ns_per_tick %.0f path_ns_per_tick %.0f transactions_per_tick %.2f frames_per_tick %.2f "
                    "timer_overhead_ns %.0f\n",
                    median(sim), median(whole), median(transactions), median(frames), overhead);
    } catch (const std::exception& e) {
        (void)std::fprintf(stderr, "magcald_sim_tick_cost: %s\n", e.what());
        return 1;
    }
    return 0;
}
