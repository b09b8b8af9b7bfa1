#include "raw_dbus_client.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

namespace magcald::testing {
namespace {

[[noreturn]] void fail_raw(const std::string& what) { throw std::runtime_error("raw D-Bus client: " + what); }

// Little-endian D-Bus marshalling of the few types a method call header needs.
class Writer {
public:
    std::vector<std::uint8_t> bytes;
    void align(std::size_t n) {
        while (bytes.size() % n) bytes.push_back(0);
    }
    void byte(std::uint8_t b) { bytes.push_back(b); }
    void u32(std::uint32_t v) {
        align(4);
        for (int i = 0; i < 4; ++i) bytes.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    }
    void set_u32(std::size_t at, std::uint32_t v) {
        for (int i = 0; i < 4; ++i) bytes[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
    }
    void string(const std::string& s) {  // 's' and 'o'
        u32(static_cast<std::uint32_t>(s.size()));
        bytes.insert(bytes.end(), s.begin(), s.end());
        bytes.push_back(0);
    }
    void signature(const std::string& s) {  // 'g'
        byte(static_cast<std::uint8_t>(s.size()));
        bytes.insert(bytes.end(), s.begin(), s.end());
        bytes.push_back(0);
    }
    // A header field: struct (byte code, variant).
    void field(std::uint8_t code, char type, const std::string& value) {
        align(8);
        byte(code);
        signature(std::string(1, type));
        if (type == 'g') signature(value);
        else string(value);
    }
    void field_u32(std::uint8_t code, std::uint32_t value) {
        align(8);
        byte(code);
        signature("u");
        u32(value);
    }
};

std::uint32_t read_u32(const std::uint8_t* p) {
    return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
           static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

std::string hex(const std::string& text) {
    static const char* digits = "0123456789abcdef";
    std::string out;
    for (unsigned char c : text) {
        out += digits[c >> 4];
        out += digits[c & 15];
    }
    return out;
}

sockaddr_un socket_address(const std::string& address, socklen_t& length) {
    sockaddr_un sa{};
    sa.sun_family = AF_UNIX;
    auto value_of = [&](const std::string& key) -> std::string {
        const auto at = address.find(key + "=");
        if (at == std::string::npos) return "";
        const auto end = address.find(',', at);
        return address.substr(at + key.size() + 1, end == std::string::npos ? std::string::npos : end - at - key.size() - 1);
    };
    if (const std::string path = value_of("path"); !path.empty()) {
        std::strncpy(sa.sun_path, path.c_str(), sizeof sa.sun_path - 1);
        length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + path.size() + 1);
    } else if (const std::string name = value_of("abstract"); !name.empty()) {
        std::memcpy(sa.sun_path + 1, name.data(), std::min(name.size(), sizeof sa.sun_path - 2));
        length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + 1 + name.size());
    } else {
        fail_raw("cannot read the socket of " + address);
    }
    return sa;
}

}  // namespace

RawDbusClient::RawDbusClient(const std::string& address) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) fail_raw("socket");
    socklen_t length = 0;
    const sockaddr_un sa = socket_address(address, length);
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&sa), length) != 0) fail_raw("connect to " + address);
    auto send_text = [&](const std::string& text) {
        if (::send(fd_, text.data(), text.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(text.size())) fail_raw("send");
    };
    auto read_line = [&] {
        std::string line;
        char c = 0;
        while (line.size() < 512 && ::recv(fd_, &c, 1, 0) == 1) {
            line += c;
            if (line.ends_with("\r\n")) return line;
        }
        fail_raw("no answer during authentication");
    };
    send_text(std::string(1, '\0') + "AUTH EXTERNAL " + hex(std::to_string(::getuid())) + "\r\n");
    if (!read_line().starts_with("OK ")) fail_raw("EXTERNAL authentication refused");
    send_text("NEGOTIATE_UNIX_FD\r\n");
    if (!read_line().starts_with("AGREE_UNIX_FD")) fail_raw("the bus does not pass descriptors");
    send_text("BEGIN\r\n");
    // The Hello every connection says first; its reply (our unique name) is not needed.
    send_message(method_call("org.freedesktop.DBus", "/org/freedesktop/DBus", "org.freedesktop.DBus", "Hello", "",
                             {}, 0),
                 {});
}

RawDbusClient::~RawDbusClient() {
    if (fd_ >= 0) ::close(fd_);
}

std::vector<std::uint8_t> RawDbusClient::method_call(const std::string& destination, const std::string& path,
                                                     const std::string& interface, const std::string& member,
                                                     const std::string& signature,
                                                     const std::vector<std::uint8_t>& body, std::size_t fd_count) {
    Writer w;
    w.byte('l'), w.byte(1), w.byte(0), w.byte(1);  // little-endian, method call, no flags, version 1
    w.u32(static_cast<std::uint32_t>(body.size()));
    w.u32(0);  // the serial, set when sent
    const std::size_t fields_at = w.bytes.size();
    w.u32(0);
    const std::size_t start = w.bytes.size();
    w.field(1, 'o', path);
    w.field(2, 's', interface);
    w.field(3, 's', member);
    w.field(6, 's', destination);
    if (!signature.empty()) w.field(8, 'g', signature);
    if (fd_count > 0) w.field_u32(9, static_cast<std::uint32_t>(fd_count));
    w.set_u32(fields_at, static_cast<std::uint32_t>(w.bytes.size() - start));
    w.align(8);
    w.bytes.insert(w.bytes.end(), body.begin(), body.end());
    return w.bytes;
}

std::uint32_t RawDbusClient::send_message(std::vector<std::uint8_t> message, const std::vector<int>& fds) {
    const std::uint32_t serial = ++serial_;
    for (int i = 0; i < 4; ++i) message[8 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(serial >> (8 * i));
    iovec io{message.data(), message.size()};
    msghdr msg{};
    msg.msg_iov = &io;
    msg.msg_iovlen = 1;
    std::vector<char> control(CMSG_SPACE(sizeof(int) * fds.size()));
    if (!fds.empty()) {
        msg.msg_control = control.data();
        msg.msg_controllen = control.size();
        cmsghdr* c = CMSG_FIRSTHDR(&msg);
        c->cmsg_level = SOL_SOCKET;
        c->cmsg_type = SCM_RIGHTS;
        c->cmsg_len = CMSG_LEN(sizeof(int) * fds.size());
        std::memcpy(CMSG_DATA(c), fds.data(), sizeof(int) * fds.size());
    }
    if (::sendmsg(fd_, &msg, MSG_NOSIGNAL) != static_cast<ssize_t>(message.size())) fail_raw("sendmsg");
    return serial;
}

std::uint32_t RawDbusClient::call_u32_with_fds(const std::string& destination, const std::string& path,
                                               const std::string& interface, const std::string& member,
                                               std::uint32_t value, const std::vector<int>& fds) {
    Writer body;
    body.u32(value);
    return send_message(method_call(destination, path, interface, member, "u", body.bytes, fds.size()), fds);
}

RawDbusClient::Read RawDbusClient::read_message(int timeout_ms, std::uint8_t& type, std::uint32_t& reply_serial,
                                 std::string& error_name) {
    for (;;) {
        if (buffer_.size() >= 16) {
            const std::uint32_t body = read_u32(&buffer_[4]);
            const std::uint32_t fields = read_u32(&buffer_[12]);
            const std::size_t header = (16 + fields + 7) / 8 * 8;
            if (buffer_.size() >= header + body) {
                type = buffer_[1];
                reply_serial = 0;
                error_name.clear();
                std::size_t at = 16;
                while (at < 16 + fields) {
                    at = (at + 7) / 8 * 8;
                    const std::uint8_t code = buffer_[at];
                    const std::uint8_t sig_len = buffer_[at + 1];
                    const char sig = static_cast<char>(buffer_[at + 2]);
                    at += 3 + sig_len;
                    if (sig == 'u') {
                        at = (at + 3) / 4 * 4;
                        if (code == 5) reply_serial = read_u32(&buffer_[at]);
                        at += 4;
                    } else if (sig == 's' || sig == 'o') {
                        at = (at + 3) / 4 * 4;
                        const std::uint32_t n = read_u32(&buffer_[at]);
                        if (code == 4) error_name.assign(reinterpret_cast<const char*>(&buffer_[at + 4]), n);
                        at += 4 + n + 1;
                    } else if (sig == 'g') {
                        at += 1 + buffer_[at] + 1;
                    } else {
                        fail_raw("unexpected header field type");
                    }
                }
                buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(header + body));
                return Read::message;
            }
        }
        pollfd p{fd_, POLLIN, 0};
        const int ready = ::poll(&p, 1, timeout_ms);
        if (ready < 0 && errno == EINTR) continue;
        if (ready < 0) fail_raw("poll");
        if (ready == 0) return Read::timeout;
        std::uint8_t chunk[4096];
        const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return Read::closed;
        buffer_.insert(buffer_.end(), chunk, chunk + n);
    }
}

std::string RawDbusClient::wait_reply(std::uint32_t serial, int timeout_ms) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) return "timeout";
        std::uint8_t type = 0;
        std::uint32_t reply_serial = 0;
        std::string error_name;
        const Read read = read_message(static_cast<int>(left.count()), type, reply_serial, error_name);
        if (read == Read::timeout) return "timeout";
        if (read == Read::closed) return "closed";
        if (reply_serial != serial) continue;
        if (type == 2) return "";
        if (type == 3) return error_name;
    }
}

}  // namespace magcald::testing
