#include "magcald/service/nmea_output.hpp"

#include "magcald/core/error.hpp"
#include "magcald/service/callback_guard.hpp"
#include "magcald/service/log.hpp"
#include "magcald/service/timer_period.hpp"
#include "magcald/sys/clock.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <arpa/inet.h>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <netinet/in.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace magcald::service {
namespace {

constexpr std::uint64_t kLogIntervalUsec = 60'000'000;  // a repeated network complaint, once a minute
constexpr int kListenBacklog = 8;
constexpr std::string_view kClientLeft = "it closed the connection";

// Why a socket call failed, with the hint a hardened unit needs: magcald.service allows only
// AF_UNIX until the NMEA drop-in (docs/integrations.md) relaxes it.
std::string socket_failure(const char* what, const IpEndpoint& endpoint, int error) {
    std::string words = fmt::format("{} {}:{}: {}", what, endpoint.address, endpoint.port, std::strerror(error));
    if (error == EAFNOSUPPORT || error == EPERM || error == EACCES)
        words += " (under systemd, magcald.service forbids the network until the NMEA drop-in is installed: "
                 "docs/integrations.md)";
    return words;
}

// The endpoint as a socket address; the config parser has checked the text.
socklen_t to_sockaddr(const IpEndpoint& endpoint, sockaddr_storage& out) {
    out = {};
    auto* v4 = reinterpret_cast<sockaddr_in*>(&out);
    if (::inet_pton(AF_INET, endpoint.address.c_str(), &v4->sin_addr) == 1) {
        v4->sin_family = AF_INET;
        v4->sin_port = htons(endpoint.port);
        return sizeof(sockaddr_in);
    }
    auto* v6 = reinterpret_cast<sockaddr_in6*>(&out);
    if (::inet_pton(AF_INET6, endpoint.address.c_str(), &v6->sin6_addr) == 1) {
        v6->sin6_family = AF_INET6;
        v6->sin6_port = htons(endpoint.port);
        return sizeof(sockaddr_in6);
    }
    throw Error(fmt::format("[Nmea]: {} is not a numeric IP address", endpoint.address));
}

std::string peer_name(const sockaddr_storage& peer) {
    std::array<char, INET6_ADDRSTRLEN> text{};
    if (peer.ss_family == AF_INET) {
        const auto* v4 = reinterpret_cast<const sockaddr_in*>(&peer);
        ::inet_ntop(AF_INET, &v4->sin_addr, text.data(), text.size());
        return fmt::format("{}:{}", text.data(), ntohs(v4->sin_port));
    }
    const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&peer);
    ::inet_ntop(AF_INET6, &v6->sin6_addr, text.data(), text.size());
    return fmt::format("[{}]:{}", text.data(), ntohs(v6->sin6_port));
}

std::string sentence_names(const std::vector<NmeaSentence>& sentences) {
    std::string names;
    for (const NmeaSentence s : sentences) {
        if (!names.empty()) names += ' ';
        names += nmea_sentence_name(s);
    }
    return names;
}

// A valid heading: the states in which the daemon publishes one it stands behind.
bool heading_trusted(const PublishedState& state) {
    return state.sample.valid && std::isfinite(state.sample.heading_deg) &&
           (state.state == SensorState::Running || state.state == SensorState::Disturbed);
}

}  // namespace

NmeaReading nmea_reading_of(const PublishedState& state, bool declination_given) {
    NmeaReading reading{kNaN, std::nullopt, kNaN, kNaN, kNaN};
    if (!heading_trusted(state)) return reading;
    reading.magnetic_heading_deg = state.sample.heading_deg;
    const bool declination_known = state.declination_source == DeclinationSource::Model ||
                                   (state.declination_source == DeclinationSource::Config && declination_given);
    if (declination_known) reading.variation_deg = state.declination_deg;
    reading.rate_of_turn_deg_per_s = state.rate_of_turn_dps;
    reading.pitch_deg = state.sample.pitch_deg;
    reading.roll_deg = state.sample.roll_deg;
    return reading;
}

NmeaOutput::NmeaOutput(sd_event* event, const NmeaConfig& config, ReadingSource source)
    : config_(config), source_(std::move(source)), event_(event) {
    if (config_.udp) open_udp();
    if (config_.tcp) open_tcp();
    start_timer(event);
}

NmeaOutput::~NmeaOutput() = default;

void NmeaOutput::open_udp() {
    udp_to_length_ = to_sockaddr(*config_.udp, udp_to_);
    udp_fd_.reset(::socket(udp_to_.ss_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
    if (!udp_fd_) throw Error(socket_failure("[Nmea] Udp=: cannot open a UDP socket for", *config_.udp, errno));
    // A broadcast address (192.168.1.255) needs it; a unicast one ignores it.
    const int on = 1;
    if (udp_to_.ss_family == AF_INET && ::setsockopt(udp_fd_.get(), SOL_SOCKET, SO_BROADCAST, &on, sizeof on) != 0)
        throw Error(socket_failure("[Nmea] Udp=: cannot allow broadcasts to", *config_.udp, errno));
    log(LogLevel::Info, "NMEA: sending {} (talker {}) {} times a second to udp {}:{}", sentence_names(config_.sentences),
        config_.talker, config_.rate_hz, config_.udp->address, config_.udp->port);
}

void NmeaOutput::open_tcp() {
    sockaddr_storage address{};
    const socklen_t length = to_sockaddr(*config_.tcp, address);
    listen_fd_.reset(::socket(address.ss_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
    if (!listen_fd_) throw Error(socket_failure("[Nmea] Tcp=: cannot open a TCP socket for", *config_.tcp, errno));
    const int on = 1;
    ::setsockopt(listen_fd_.get(), SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);  // a restart must not wait TIME_WAIT out
    if (::bind(listen_fd_.get(), reinterpret_cast<const sockaddr*>(&address), length) != 0)
        throw Error(socket_failure("[Nmea] Tcp=: cannot listen on", *config_.tcp, errno));
    if (::listen(listen_fd_.get(), kListenBacklog) != 0)
        throw Error(socket_failure("[Nmea] Tcp=: cannot listen on", *config_.tcp, errno));
    sockaddr_storage bound{};
    socklen_t bound_length = sizeof bound;
    ::getsockname(listen_fd_.get(), reinterpret_cast<sockaddr*>(&bound), &bound_length);
    tcp_port_ = ntohs(bound.ss_family == AF_INET ? reinterpret_cast<sockaddr_in*>(&bound)->sin_port
                                                 : reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port);
    sd_event_source* raw = nullptr;
    if (const int r = sd_event_add_io(event_, &raw, listen_fd_.get(), EPOLLIN, on_listen, this); r < 0)
        throw Error(fmt::format("[Nmea] Tcp=: cannot watch the listening socket: {}", std::strerror(-r)));
    listen_source_.reset(raw);
    log(LogLevel::Info, "NMEA: serving TCP clients on {}:{} (at most {})", config_.tcp->address, tcp_port_,
        config_.max_clients);
}

void NmeaOutput::start_timer(sd_event* event) {
    sd_event_source* raw = nullptr;
    const std::uint64_t period = period_usec(config_.rate_hz);
    if (const int r = sd_event_add_time(event, &raw, CLOCK_MONOTONIC, sys::monotonic_usec() + period,
                                        std::max<std::uint64_t>(period / 20, 100), on_timer, this);
        r < 0)
        throw Error(fmt::format("[Nmea]: cannot add the output timer: {}", std::strerror(-r)));
    timer_.reset(raw);
}

int NmeaOutput::on_timer(sd_event_source* source, std::uint64_t usec, void* userdata) {
    auto* self = static_cast<NmeaOutput*>(userdata);
    guard_event("the NMEA output", [&] { self->send(self->source_()); });
    const std::uint64_t period = period_usec(self->config_.rate_hz);
    std::uint64_t next = usec + period;
    if (const std::uint64_t now = sys::monotonic_usec(); next <= now) next = now + period;
    sd_event_source_set_time(source, next);
    sd_event_source_set_enabled(source, SD_EVENT_ONESHOT);
    return 0;
}

void NmeaOutput::send(const NmeaReading& reading) {
    const std::vector<std::string> sentences = nmea_sentences(reading, config_.sentences, config_.talker);
    if (sentences.empty()) return;
    if (udp_fd_) send_udp(sentences);
    for (auto it = clients_.begin(); it != clients_.end();) {
        const auto current = it++;
        for (const std::string& sentence : sentences) current->backlog += sentence;
        std::string why;
        if (!write_to(*current, why)) drop(current, why);
    }
}

void NmeaOutput::send_udp(const std::vector<std::string>& sentences) {
    // A sentence a datagram, as multiplexers send them (a listener may take one line a packet).
    for (const std::string& sentence : sentences) {
        if (::sendto(udp_fd_.get(), sentence.data(), sentence.size(), MSG_NOSIGNAL,
                     reinterpret_cast<const sockaddr*>(&udp_to_), udp_to_length_) >= 0)
            continue;
        const int error = errno;
        // Nobody listening at a unicast address answers with ICMP, which the next send reports:
        // not a fault of ours, and the listener may come later.
        if (error == ECONNREFUSED || error == EAGAIN || error == EWOULDBLOCK) continue;
        if (const std::uint64_t now = sys::monotonic_usec(); now - last_udp_warning_usec_ >= kLogIntervalUsec) {
            last_udp_warning_usec_ = now;
            log(LogLevel::Warning, "NMEA: {}", socket_failure("cannot send to", *config_.udp, error));
        }
        return;
    }
}

bool NmeaOutput::write_to(Client& client, std::string& why) {
    while (!client.backlog.empty()) {
        const ssize_t n = ::send(client.fd.get(), client.backlog.data(), client.backlog.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n < 0) {
            if (errno == EINTR) continue;
            if (errno == EAGAIN || errno == EWOULDBLOCK) break;
            why = std::strerror(errno);
            return false;
        }
        client.backlog.erase(0, static_cast<std::size_t>(n));
    }
    const std::uint64_t now = sys::monotonic_usec();
    if (client.backlog.empty()) {
        client.backlog_since = 0;
    } else if (client.backlog_since == 0) {
        client.backlog_since = now;
    }
    if (client.backlog.size() > kMaxClientBacklogBytes) {
        why = fmt::format("it does not read ({} bytes waiting)", client.backlog.size());
        return false;
    }
    if (client.backlog_since != 0 && now - client.backlog_since > kStuckClientUsec) {
        why = fmt::format("it has not read for {:.1f} s", static_cast<double>(now - client.backlog_since) / 1e6);
        return false;
    }
    update_write_interest(client);
    return true;
}

void NmeaOutput::update_write_interest(Client& client) {
    sd_event_source_set_io_events(client.source.get(), client.backlog.empty() ? EPOLLIN : EPOLLIN | EPOLLOUT);
}

void NmeaOutput::drop(ClientList::iterator client, const std::string& why) {
    // A client that leaves is routine (Debug: a local user must not fill the journal with it);
    // one we drop is worth a line.
    const bool left = why == kClientLeft;
    if (left) log(LogLevel::Debug, "NMEA: TCP client {} left", client->peer);
    else log(LogLevel::Notice, "NMEA: TCP client {} dropped: {}", client->peer, why);
    clients_.erase(client);  // its event source first (declared after the descriptor), then the descriptor
}

int NmeaOutput::on_listen(sd_event_source* /*source*/, int /*fd*/, std::uint32_t /*events*/, void* userdata) {
    auto* self = static_cast<NmeaOutput*>(userdata);
    return guard_event("an NMEA client's connection", [&] { self->accept_clients(); });
}

void NmeaOutput::accept_clients() {
    for (;;) {
        sockaddr_storage peer{};
        socklen_t peer_length = sizeof peer;
        sys::UniqueFd fd(::accept4(listen_fd_.get(), reinterpret_cast<sockaddr*>(&peer), &peer_length,
                                   SOCK_NONBLOCK | SOCK_CLOEXEC));
        if (!fd) {
            if (errno == EINTR || errno == ECONNABORTED) continue;
            return;  // EAGAIN: none left; EMFILE and the like: the next connection tries again
        }
        const std::string name = peer_name(peer);
        if (clients_.size() >= static_cast<std::size_t>(config_.max_clients)) {
            if (const std::uint64_t now = sys::monotonic_usec(); now - last_refusal_log_usec_ >= kLogIntervalUsec) {
                last_refusal_log_usec_ = now;
                log(LogLevel::Warning, "NMEA: TCP client {} refused: {} clients already (MaxClients=)", name,
                    clients_.size());
            }
            continue;  // closed as fd goes
        }
        // A small send buffer: the kernel's part of a stuck client's backlog stays small too.
        const int buffer = kClientSendBufferBytes;
        ::setsockopt(fd.get(), SOL_SOCKET, SO_SNDBUF, &buffer, sizeof buffer);
        Client& client = clients_.emplace_back();
        client.fd = std::move(fd);
        client.peer = name;
        client.owner = this;
        sd_event_source* raw = nullptr;
        if (const int r = sd_event_add_io(event_, &raw, client.fd.get(), EPOLLIN, on_client, &client); r < 0) {
            clients_.pop_back();
            log(LogLevel::Warning, "NMEA: TCP client {} refused: cannot watch it: {}", name, std::strerror(-r));
            continue;
        }
        client.source.reset(raw);
        log(LogLevel::Debug, "NMEA: TCP client {} connected ({} of at most {})", name, clients_.size(),
            config_.max_clients);
    }
}

int NmeaOutput::on_client(sd_event_source* /*source*/, int /*fd*/, std::uint32_t events, void* userdata) {
    auto* client = static_cast<Client*>(userdata);
    NmeaOutput* self = client->owner;
    return guard_event("an NMEA client", [&] {
        const auto it = std::find_if(self->clients_.begin(), self->clients_.end(),
                                     [&](const Client& c) { return &c == client; });
        if (it == self->clients_.end()) return;
        std::string why;
        if ((events & EPOLLIN) != 0U) {
            // What a client sends is not for us: read it away (a bounded amount a wake-up).
            std::array<char, 1024> scratch{};
            const ssize_t n = ::recv(client->fd.get(), scratch.data(), scratch.size(), MSG_DONTWAIT);
            if (n == 0) why = kClientLeft;
            else if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) why = std::strerror(errno);
        }
        if (why.empty() && (events & (EPOLLERR | EPOLLHUP)) != 0U) why = "the connection failed";
        if (why.empty() && (events & EPOLLOUT) != 0U && self->write_to(*client, why)) return;
        if (!why.empty()) self->drop(it, why);
    });
}

}  // namespace magcald::service
