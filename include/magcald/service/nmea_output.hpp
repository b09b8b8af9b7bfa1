// The [Nmea] output: the heading as NMEA 0183 sentences (core/nmea.hpp) over UDP datagrams and
// a TCP server, on the daemon's event loop, at [Nmea] Rate=.
//
// Never in the way of a sample: every socket is non-blocking, the sampling timer has the
// loop's higher priority, and a TCP client that does not read is dropped once its backlog
// passes kMaxClientBacklogBytes or has waited kStuckClientUsec, so a stuck reader costs the
// daemon a bounded buffer for a bounded time. At most MaxClients clients; one more is
// accepted and closed at once (the listening queue must not fill with the refused).
#pragma once

#include "magcald/core/nmea.hpp"
#include "magcald/service/config.hpp"
#include "magcald/service/published_state.hpp"
#include "magcald/service/sd_handles.hpp"
#include "magcald/sys/unique_fd.hpp"

#include <cstdint>
#include <functional>
#include <list>
#include <string>
#include <sys/socket.h>

namespace magcald::service {

inline constexpr std::size_t kMaxClientBacklogBytes = 8192;  // about 20 s of the default sentences
inline constexpr std::uint64_t kStuckClientUsec = 3'000'000;
inline constexpr int kClientSendBufferBytes = 8192;          // SO_SNDBUF: the kernel's share of the backlog

// What the output sends for `state`: the heading only while the daemon has a valid one (not
// saturated, not failed), the variation only when the declination is known (Declination= given
// or the model's, not the fallback), the rate of turn and the attitude when they are there.
NmeaReading nmea_reading_of(const PublishedState& state, bool declination_given);

class NmeaOutput {
public:
    using ReadingSource = std::function<NmeaReading()>;
    // Opens the sockets and starts the timer; throws Error naming the endpoint and the cause.
    NmeaOutput(sd_event* event, const NmeaConfig& config, ReadingSource source);
    ~NmeaOutput();
    NmeaOutput(const NmeaOutput&) = delete;
    NmeaOutput& operator=(const NmeaOutput&) = delete;

    const NmeaConfig& config() const { return config_; }
    std::size_t clients() const { return clients_.size(); }
    std::uint16_t tcp_port() const { return tcp_port_; }  // the bound port (Tcp=...:0 picks one)

    // One output tick: the sentences of `reading` to every output. Public for the benchmark.
    void send(const NmeaReading& reading);

private:
    struct Client {
        sys::UniqueFd fd;
        EventSourcePtr source;
        std::string backlog;              // what the kernel did not take yet
        std::uint64_t backlog_since = 0;  // monotonic usec when the backlog began
        std::string peer;
        NmeaOutput* owner = nullptr;
    };
    using ClientList = std::list<Client>;

    void open_udp();
    void open_tcp();
    void start_timer(sd_event* event);
    void accept_clients();
    void send_udp(const std::vector<std::string>& sentences);
    // Writes what it can; false when the client is to be dropped (with why).
    bool write_to(Client& client, std::string& why);
    void drop(ClientList::iterator client, const std::string& why);
    void update_write_interest(Client& client);

    static int on_timer(sd_event_source* source, std::uint64_t usec, void* userdata);
    static int on_listen(sd_event_source* source, int fd, std::uint32_t events, void* userdata);
    static int on_client(sd_event_source* source, int fd, std::uint32_t events, void* userdata);

    NmeaConfig config_;
    ReadingSource source_;
    sd_event* event_ = nullptr;
    sys::UniqueFd udp_fd_;
    sockaddr_storage udp_to_{};
    socklen_t udp_to_length_ = 0;
    sys::UniqueFd listen_fd_;
    std::uint16_t tcp_port_ = 0;
    EventSourcePtr listen_source_;
    EventSourcePtr timer_;
    ClientList clients_;
    std::uint64_t last_udp_warning_usec_ = 0;
    std::uint64_t last_refusal_log_usec_ = 0;
};

}  // namespace magcald::service
