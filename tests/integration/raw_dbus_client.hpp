// A minimal D-Bus client speaking the wire protocol itself, for what sd-bus will not send: a
// method call whose signature does not mention the file descriptors attached to it (a hostile
// caller's ReadRaw "u" with 16 descriptors riding along). Test code only.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace magcald::testing {

class RawDbusClient {
public:
    // Connects to a D-Bus address (unix:path=... or unix:abstract=...), authenticates with
    // EXTERNAL, negotiates descriptor passing and says Hello. Throws std::runtime_error.
    explicit RawDbusClient(const std::string& address);
    ~RawDbusClient();
    RawDbusClient(const RawDbusClient&) = delete;
    RawDbusClient& operator=(const RawDbusClient&) = delete;

    // Sends a method call with one uint32 argument (signature "u") and `fds` attached, and
    // returns its serial.
    std::uint32_t call_u32_with_fds(const std::string& destination, const std::string& path,
                                    const std::string& interface, const std::string& member, std::uint32_t value,
                                    const std::vector<int>& fds);
    // Waits up to `timeout_ms` for the reply to `serial`: "" for a method return, the error
    // name for an error, "timeout" when none came, "closed" when the bus closed the connection
    // (what a bus does to a client whose message it will not take at all).
    std::string wait_reply(std::uint32_t serial, int timeout_ms);

private:
    static std::vector<std::uint8_t> method_call(const std::string& destination, const std::string& path,
                                                 const std::string& interface, const std::string& member,
                                                 const std::string& signature, const std::vector<std::uint8_t>& body,
                                                 std::size_t fd_count);
    std::uint32_t send_message(std::vector<std::uint8_t> message, const std::vector<int>& fds);
    enum class Read { message, timeout, closed };
    Read read_message(int timeout_ms, std::uint8_t& type, std::uint32_t& reply_serial, std::string& error_name);

    int fd_ = -1;
    std::uint32_t serial_ = 0;
    std::vector<std::uint8_t> buffer_;
};

}  // namespace magcald::testing
