// GetSample round-trip latency through sd-bus: N synchronous calls on one connection to a
// running magcald, then the median and the 99th percentile in microseconds.
// Usage: magcald_getsample_latency ADDRESS|system [N=2000]
#include "magcald/core/error.hpp"
#include "magcald/service/bus_connection.hpp"
#include "magcald/service/dbus_object.hpp"
#include "magcald/service/sd_handles.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

using magcald::service::BusPtr;
using magcald::service::MessagePtr;

double percentile(std::vector<double> sorted, double p) {
    const auto index = static_cast<std::size_t>(p * static_cast<double>(sorted.size() - 1) + 0.5);
    return sorted[std::min(index, sorted.size() - 1)];
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        fmt::print(stderr, "usage: {} ADDRESS|system|session [N]\n", argv[0]);
        return 2;
    }
    const int n = argc > 2 ? std::atoi(argv[2]) : 2000;
    BusPtr bus;
    try {
        bus = magcald::service::connect_bus(argv[1]);
    } catch (const magcald::Error& e) {
        fmt::print(stderr, "{}\n", e.what());
        return 1;
    }
    std::vector<double> micros;
    micros.reserve(static_cast<std::size_t>(n));
    for (int i = 0; i < n + 50; ++i) {
        sd_bus_error error = SD_BUS_ERROR_NULL;
        sd_bus_message* raw = nullptr;
        const auto start = std::chrono::steady_clock::now();
        const int r = sd_bus_call_method(bus.get(), magcald::service::kBusName, magcald::service::kObjectPath,
                                         magcald::service::kInterface, "GetSample", &error, &raw, "");
        const auto end = std::chrono::steady_clock::now();
        MessagePtr reply(raw);
        if (r < 0) {
            fmt::print(stderr, "GetSample failed: {}\n", error.message ? error.message : std::strerror(-r));
            sd_bus_error_free(&error);
            return 1;
        }
        if (i >= 50) micros.push_back(std::chrono::duration<double, std::micro>(end - start).count());  // 50 warm-up
    }
    std::sort(micros.begin(), micros.end());
    fmt::print("sd-bus GetSample round trip over {} calls: median {:.0f} us, p99 {:.0f} us, max {:.0f} us\n", n,
               percentile(micros, 0.5), percentile(micros, 0.99), micros.back());
    return 0;
}
