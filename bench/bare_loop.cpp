// The floor no sampling daemon can beat: an sd-event loop connected to the same bus as the
// daemon, owning a name, woken by a CLOCK_MONOTONIC timer at the same rate with the same
// accuracy and rescheduling as magcald's sample timer, and doing nothing else. bench/floor.sh
// runs it beside `magcald run` and compares CPU time per wake-up and peak RSS.
// Usage: magcald_bare_loop ADDRESS RATE_HZ   (prints "ready" once the name is owned)
// Plain sd-bus/sd-event only, no project code: what is left is the cost of being there.
#include <systemd/sd-bus.h>
#include <systemd/sd-event.h>

#ifdef MAGCALD_BARE_LOOP_CXX_RUNTIME
// magcald_bare_loop_cxx: the same loop as a C++ program that uses the standard library's streams,
// as any program with a C++ command-line parser does (CLI11 includes <iostream>). Its memory is
// the floor under the project's fixed stack: libstdc++ and libm mapped, the streams' locales
// set up. The plain loop above maps neither.
#include <iostream>
#endif

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

namespace {

std::uint64_t period_usec = 0;

std::uint64_t monotonic_usec() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1000000u + static_cast<std::uint64_t>(ts.tv_nsec) / 1000u;
}

// As the daemon's on_tick: next one period after this one was due, skipping missed ticks.
int on_tick(sd_event_source* source, std::uint64_t usec, void*) {
    std::uint64_t next = usec + period_usec;
    const std::uint64_t now = monotonic_usec();
    if (next <= now) next = now + period_usec;
    sd_event_source_set_time(source, next);
    sd_event_source_set_enabled(source, SD_EVENT_ONESHOT);
    return 0;
}

int fail(const char* what, int r) {
    std::fprintf(stderr, "magcald_bare_loop: %s: %s\n", what, std::strerror(-r));
    return 1;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: %s ADDRESS RATE_HZ\n", argv[0]);
        return 2;
    }
    const double rate = std::atof(argv[2]);
    if (!(rate > 0 && rate <= 1000)) {
        std::fprintf(stderr, "magcald_bare_loop: RATE_HZ must be a number in (0, 1000], not '%s'\n", argv[2]);
        return 2;
    }
    period_usec = static_cast<std::uint64_t>(1e6 / rate + 0.5);

    sd_event* event = nullptr;
    int r = sd_event_new(&event);  // as the daemon (sd_event_default checks its thread on every call)
    if (r < 0) return fail("sd_event_new", r);
    // SIGTERM/SIGINT end the loop, as in the daemon (signalfd sources, not handlers).
    sigset_t mask;
    sigemptyset(&mask);
    sigaddset(&mask, SIGTERM);
    sigaddset(&mask, SIGINT);
    sigprocmask(SIG_BLOCK, &mask, nullptr);
    sd_event_add_signal(event, nullptr, SIGTERM, nullptr, nullptr);
    sd_event_add_signal(event, nullptr, SIGINT, nullptr, nullptr);

    sd_bus* bus = nullptr;
    r = sd_bus_new(&bus);
    if (r >= 0) r = sd_bus_set_address(bus, argv[1]);
    if (r >= 0) r = sd_bus_set_bus_client(bus, 1);
    if (r >= 0) r = sd_bus_start(bus);
    if (r < 0) return fail("connecting to the bus", r);
    r = sd_bus_attach_event(bus, event, SD_EVENT_PRIORITY_NORMAL);
#ifdef MAGCALD_BARE_LOOP_CXX_RUNTIME
    const char* name = "org.magcald.BareLoopCxx";
#else
    const char* name = "org.magcald.BareLoop";
#endif
    if (r >= 0) r = sd_bus_request_name(bus, name, 0);
    if (r < 0) return fail("owning the bare loop's name", r);

    sd_event_source* timer = nullptr;
    r = sd_event_add_time(event, &timer, CLOCK_MONOTONIC, monotonic_usec(),
                          std::max<std::uint64_t>(period_usec / 20, 100), on_tick, nullptr);
    if (r < 0) return fail("adding the timer", r);
    sd_event_source_set_priority(timer, SD_EVENT_PRIORITY_IMPORTANT);

#ifdef MAGCALD_BARE_LOOP_CXX_RUNTIME
    std::cout << "ready" << std::endl;
#else
    std::printf("ready\n");
    std::fflush(stdout);
#endif
    r = sd_event_loop(event);
    sd_event_source_unref(timer);
    sd_bus_flush_close_unref(bus);
    sd_event_unref(event);
    return r < 0 ? fail("the event loop", r) : 0;
}
