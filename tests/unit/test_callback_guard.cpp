// No exception crosses into sd-bus or sd-event: the guards answer as C expects.
#include "magcald/service/callback_guard.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace magcald::service {
namespace {

struct Error {
    sd_bus_error error = SD_BUS_ERROR_NULL;
    ~Error() { sd_bus_error_free(&error); }
    std::string name() const { return error.name ? error.name : ""; }
    std::string message() const { return error.message ? error.message : ""; }
};

TEST(CallbackGuard, AMethodBodysResultPassesThrough) {
    Error e;
    EXPECT_EQ(guard_method(&e.error, "M", [] { return 1; }), 1);
    EXPECT_EQ(e.name(), "");
}

TEST(CallbackGuard, EveryExceptionBecomesADbusError) {
    {
        Error e;
        EXPECT_LT(guard_method(&e.error, "M", []() -> int { throw ParseError("count must be 1..1000"); }), 0);
        EXPECT_EQ(e.name(), SD_BUS_ERROR_INVALID_ARGS);
        EXPECT_EQ(e.message(), "count must be 1..1000");
    }
    {
        Error e;
        EXPECT_LT(guard_method(&e.error, "M", []() -> int { throw std::bad_alloc(); }), 0);
        EXPECT_EQ(e.name(), SD_BUS_ERROR_NO_MEMORY);
    }
    {
        Error e;
        EXPECT_LT(guard_method(&e.error, "M", []() -> int { throw std::runtime_error("disk full"); }), 0);
        EXPECT_EQ(e.name(), SD_BUS_ERROR_FAILED);
        EXPECT_EQ(e.message(), "disk full");
    }
    {
        Error e;
        EXPECT_LT(guard_method(&e.error, "M", []() -> int { throw 42; }), 0);
        EXPECT_EQ(e.name(), SD_BUS_ERROR_FAILED);
    }
}

TEST(CallbackGuard, AnEventBodyAlwaysReturnsZeroSoItsSourceStaysArmed) {
    EXPECT_EQ(guard_event("tick", [] {}), 0);
    EXPECT_EQ(guard_event("tick", [] { throw std::bad_alloc(); }), 0);
    EXPECT_EQ(guard_event("tick", [] { throw std::logic_error("x"); }), 0);
}

}  // namespace
}  // namespace magcald::service
