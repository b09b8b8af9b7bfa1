// sd-bus and sd-event are C: an exception must never unwind through them. Every callback the
// daemon gives them runs its body through one of these, which catch everything, log it, and
// answer as C expects (a D-Bus error for a method, 0 for an event: the sample is skipped,
// the source stays armed).
#pragma once

#include "magcald/core/error.hpp"

#include <systemd/sd-bus.h>

#include <exception>
#include <new>
#include <utility>

namespace magcald::service {

// Logs without allocating (the failure may be an exhausted heap).
void log_callback_failure(const char* where, const char* why) noexcept;

// Makes a set error's message well-formed UTF-8, each byte that is not as \xNN: D-Bus refuses
// any other string, and sd-bus then sends no reply at all (the caller waits for its timeout).
// Every method's and getter's error passes here (guard_method). Returns `r` (negative: a set
// error's errno when `r` was not).
int bus_safe_error(sd_bus_error* error, int r) noexcept;

// After a method handler: when it failed (`r` < 0 or `error` set), sends the error reply itself
// rather than leaving it to sd-bus, which drops a reply it cannot send without a word. One
// that cannot be sent is logged and a plain Failed tried instead. Returns 1 then (handled,
// `error` freed), `r` otherwise.
int reply_to_failed_call(sd_bus_message* call, const char* method, int r, sd_bus_error* error) noexcept;

// A method handler's body: ParseError -> InvalidArgs with its words; anything else -> Failed
// (NoMemory for bad_alloc), logged. The error's message is made well-formed UTF-8.
template <typename Body>
int guard_method(sd_bus_error* error, const char* method, Body&& body) noexcept {
    int r = 0;
    try {
        r = body();
    } catch (const ParseError& e) {
        r = sd_bus_error_setf(error, SD_BUS_ERROR_INVALID_ARGS, "%s", e.what());
    } catch (const std::bad_alloc&) {
        log_callback_failure(method, "out of memory");
        r = sd_bus_error_set_const(error, SD_BUS_ERROR_NO_MEMORY, "out of memory");
    } catch (const std::exception& e) {
        log_callback_failure(method, e.what());
        r = sd_bus_error_setf(error, SD_BUS_ERROR_FAILED, "%s", e.what());
    } catch (...) {
        log_callback_failure(method, "unknown exception");
        r = sd_bus_error_set_const(error, SD_BUS_ERROR_FAILED, "internal error");
    }
    return bus_safe_error(error, r);
}

// A method call's handler (not a property getter): guard_method, then the error reply sent
// and checked here (reply_to_failed_call), so every call gets an answer or a log line.
template <typename Body>
int guard_call(sd_bus_message* call, sd_bus_error* error, const char* method, Body&& body) noexcept {
    return reply_to_failed_call(call, method, guard_method(error, method, std::forward<Body>(body)), error);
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
