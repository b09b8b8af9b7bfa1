#include "magcald/service/callback_guard.hpp"

#include "magcald/core/text.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

namespace magcald::service {

int bus_safe_error(sd_bus_error* error, int r) noexcept {
    if (!sd_bus_error_is_set(error) || !error->message || is_valid_utf8(error->message)) return r;
    int set = 0;
    try {
        const std::string name = error->name;
        const std::string message = valid_utf8_text(error->message);
        sd_bus_error_free(error);
        set = sd_bus_error_set(error, name.c_str(), message.c_str());
    } catch (...) {  // bad_alloc: the escaped text does not fit
        sd_bus_error_free(error);
        set = sd_bus_error_set_const(error, SD_BUS_ERROR_NO_MEMORY, "out of memory");
    }
    return r < 0 ? r : set;
}

int reply_to_failed_call(sd_bus_message* call, const char* method, int r, sd_bus_error* error) noexcept {
    if (r >= 0 && !sd_bus_error_is_set(error)) return r;
    int sent = sd_bus_reply_method_errno(call, r < 0 ? r : -EIO, error);
    if (sent < 0) {
        char why[256];
        (void)std::snprintf(why, sizeof why, "cannot send its error reply (%s): %s",
                            error->name ? error->name : "errno", std::strerror(-sent));
        log_callback_failure(method, why);
        sent = sd_bus_reply_method_errorf(call, SD_BUS_ERROR_FAILED, "%s failed, and its error reply could not be sent",
                                          method);
        if (sent < 0) log_callback_failure(method, "cannot send even a plain Failed reply: the caller gets none");
    }
    sd_bus_error_free(error);
    return 1;
}

}  // namespace magcald::service
