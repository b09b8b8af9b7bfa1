// sd-bus and sd-event are C: an exception must never unwind through them. Every callback the
// daemon gives them runs its body through one of these, which catch everything, log it, and
// answer as C expects (a D-Bus error for a method, 0 for an event: the sample is skipped,
// the source stays armed).
#pragma once

#include "magcald/core/error.hpp"

#include <systemd/sd-bus.h>

#include <exception>
#include <new>

namespace magcald::service {

// Logs without allocating (the failure may be an exhausted heap).
void log_callback_failure(const char* where, const char* why) noexcept;

// A method handler's body: ParseError -> InvalidArgs with its words; anything else -> Failed
// (NoMemory for bad_alloc), logged.
template <typename Body>
int guard_method(sd_bus_error* error, const char* method, Body&& body) noexcept {
    try {
        return body();
    } catch (const ParseError& e) {
        return sd_bus_error_setf(error, SD_BUS_ERROR_INVALID_ARGS, "%s", e.what());
    } catch (const std::bad_alloc&) {
        log_callback_failure(method, "out of memory");
        return sd_bus_error_set_const(error, SD_BUS_ERROR_NO_MEMORY, "out of memory");
    } catch (const std::exception& e) {
        log_callback_failure(method, e.what());
        return sd_bus_error_setf(error, SD_BUS_ERROR_FAILED, "%s", e.what());
    } catch (...) {
        log_callback_failure(method, "unknown exception");
        return sd_bus_error_set_const(error, SD_BUS_ERROR_FAILED, "internal error");
    }
}

// An event callback's body (timers, signals, deferred work).
template <typename Body>
int guard_event(const char* where, Body&& body) noexcept {
    try {
        body();
    } catch (const std::bad_alloc&) {
        log_callback_failure(where, "out of memory");
    } catch (const std::exception& e) {
        log_callback_failure(where, e.what());
    } catch (...) {
        log_callback_failure(where, "unknown exception");
    }
    return 0;
}

}  // namespace magcald::service
