// Shared by the tests of refusals: the message of the error a call is refused with.
#pragma once

#include "magcald/core/error.hpp"
#include "magcald/service/config.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <string>

namespace magcald::test {

// The message of the FitError `fit_call` throws; a test failure if it throws none.
inline std::string fit_error_of(const std::function<void()>& fit_call) {
    try {
        fit_call();
    } catch (const FitError& e) {
        return e.what();
    }
    ADD_FAILURE() << "expected a FitError";
    return {};
}

// The message of the ParseError the daemon config `text` is refused with, or "no error".
inline std::string config_error_of(const std::string& text) {
    try {
        service::parse_config(text, "test.conf");
    } catch (const ParseError& e) {
        return e.what();
    }
    return "no error";
}

}  // namespace magcald::test
