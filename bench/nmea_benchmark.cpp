// The NMEA output's cost a sentence (issue #21's target: under 5 us of CPU), against its floor
// measured in the same run: a bare sendto() of a datagram of the same size to the same socket.
//   build/bench/magcald_nmea_benchmark
// Each figure is the calling thread's CPU time (Google Benchmark's cpu_time).
#include "magcald/core/nmea.hpp"
#include "magcald/service/nmea_output.hpp"

#include <arpa/inet.h>
#include <benchmark/benchmark.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>

namespace {

using magcald::NmeaReading;
using magcald::NmeaSentence;

const NmeaReading kReading{123.45, 2.5, 1.2, 3.4, -5.6};  // every sentence has its data
const std::vector<NmeaSentence> kAll{NmeaSentence::Hdg, NmeaSentence::Hdm, NmeaSentence::Hdt, NmeaSentence::Rot,
                                     NmeaSentence::Xdr};

// A UDP socket bound to an ephemeral loopback port, read by nobody (datagrams are dropped
// when its buffer fills: the sender's cost is the same).
struct UdpSink {
    int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    int port = 0;
    UdpSink() {
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        socklen_t n = sizeof a;
        ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
        port = ntohs(a.sin_port);
    }
    ~UdpSink() { ::close(fd); }
};

void BM_FormatOnly(benchmark::State& state) {
    std::size_t sentences = 0;
    for (auto _ : state) {
        auto out = magcald::nmea_sentences(kReading, kAll, "HC");
        sentences += out.size();
        benchmark::DoNotOptimize(out);
    }
    state.SetItemsProcessed(static_cast<std::int64_t>(sentences));
}
BENCHMARK(BM_FormatOnly);

// The floor: sendto() of a 30-byte datagram, what the output's UDP path cannot do without.
void BM_FloorBareSendto(benchmark::State& state) {
    UdpSink sink;
    const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(static_cast<std::uint16_t>(sink.port));
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    const std::string datagram = "$HCHDG,123.5,,,2.5,E*00\r\n";
    for (auto _ : state)
        benchmark::DoNotOptimize(::sendto(fd, datagram.data(), datagram.size(), MSG_NOSIGNAL,
                                          reinterpret_cast<const sockaddr*>(&to), sizeof to));
    state.SetItemsProcessed(state.iterations());
    ::close(fd);
}
BENCHMARK(BM_FloorBareSendto);

magcald::service::NmeaConfig config_for(std::optional<magcald::service::IpEndpoint> udp,
                                        std::optional<magcald::service::IpEndpoint> tcp) {
    magcald::service::NmeaConfig c;
    c.sentences = kAll;
    c.rate_hz = 0.1;  // the benchmark calls send() itself; the output's own timer stays out of the way
    c.udp = std::move(udp);
    c.tcp = std::move(tcp);
    return c;
}

// The whole UDP output a sentence: formatting, then a datagram each.
void BM_OutputUdp(benchmark::State& state) {
    UdpSink sink;
    sd_event* event = nullptr;
    sd_event_new(&event);
    {
        magcald::service::NmeaOutput output(
            event, config_for(magcald::service::IpEndpoint{"127.0.0.1", static_cast<std::uint16_t>(sink.port)}, {}),
            [] { return kReading; });
        for (auto _ : state) output.send(kReading);
    }
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kAll.size()));
    sd_event_unref(event);
}
BENCHMARK(BM_OutputUdp);

// The TCP output a sentence, to one connected client, drained every 20 sends with the timer
// paused (the output's own backlog bound is 8 KiB: 20 sends are about 3 KiB).
void BM_OutputTcpOneClient(benchmark::State& state) {
    sd_event* event = nullptr;
    sd_event_new(&event);
    {
        magcald::service::NmeaOutput output(event, config_for({}, magcald::service::IpEndpoint{"127.0.0.1", 0}),
                                            [] { return kReading; });
        const int client = ::socket(AF_INET, SOCK_STREAM, 0);
        sockaddr_in to{};
        to.sin_family = AF_INET;
        to.sin_port = htons(output.tcp_port());
        to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        ::connect(client, reinterpret_cast<sockaddr*>(&to), sizeof to);
        while (output.clients() == 0) sd_event_run(event, 100'000);  // the accept
        char buffer[65536];
        int sends = 0;
        for (auto _ : state) {
            output.send(kReading);
            if (++sends % 20 == 0) {
                state.PauseTiming();
                while (::recv(client, buffer, sizeof buffer, MSG_DONTWAIT) > 0) {
                }
                state.ResumeTiming();
            }
        }
        if (output.clients() != 1) state.SkipWithError("the client was dropped");
        ::close(client);
    }
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kAll.size()));
    sd_event_unref(event);
}
BENCHMARK(BM_OutputTcpOneClient);

}  // namespace

BENCHMARK_MAIN();
