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

// sd-bus sends no reply at all for an error whose message is not UTF-8 (the caller times out):
// every error a method or getter returns is made well-formed, the bad bytes shown as \xNN.
TEST(CallbackGuard, AnErrorMessageThatIsNotUtf8IsEscapedWhateverSetIt) {
    {
        Error e;
        EXPECT_LT(guard_method(&e.error, "M", []() -> int { throw ParseError("Method: '\xff\xfe' is not a method"); }),
                  0);
        EXPECT_EQ(e.name(), SD_BUS_ERROR_INVALID_ARGS);
        EXPECT_EQ(e.message(), "Method: '\\xff\\xfe' is not a method");
    }
    {
        Error e;
        int set = 0;
        const int r = guard_method(&e.error, "M", [&] {
            set = sd_bus_error_setf(&e.error, SD_BUS_ERROR_FAILED, "no device /dev/i2c-%s", "\xff");
            return set;
        });
        EXPECT_LT(r, 0);
        EXPECT_EQ(r, set) << "the body's errno is kept";
        EXPECT_EQ(e.name(), SD_BUS_ERROR_FAILED);
        EXPECT_EQ(e.message(), "no device /dev/i2c-\\xff");
    }
    {
        Error e;
        EXPECT_LT(guard_method(&e.error, "M", []() -> int { throw std::runtime_error("caf\xc3\xa9 \xc3"); }), 0);
        EXPECT_EQ(e.message(), "caf\xc3\xa9 \\xc3") << "well-formed UTF-8 kept, the cut-off byte escaped";
    }
}

TEST(CallbackGuard, AnEventBodyAlwaysReturnsZeroSoItsSourceStaysArmed) {
    EXPECT_EQ(guard_event("tick", [] {}), 0);
    EXPECT_EQ(guard_event("tick", [] { throw std::bad_alloc(); }), 0);
    EXPECT_EQ(guard_event("tick", [] { throw std::logic_error("x"); }), 0);
}

}  // namespace
}  // namespace magcald::service
