// The [Nmea] output of the real daemon on the simulated chip: the sentences a TCP client reads
// against the daemon's own D-Bus heading, Debian's real gpsd decoding them (gpspipe -w), a
// client that stops reading dropped while the samples keep their rate, and the client bound.
#include "dbus_harness.hpp"

#include <fmt/core.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <regex>
#include <set>
#include <sstream>

namespace magcald::testing {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

// A port nobody uses now (bound to 0, read back, closed): the daemon or gpsd binds it next.
int free_port(int type) {
    const int fd = ::socket(AF_INET, type, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof address;
    if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 ||
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0)
        throw std::runtime_error("cannot find a free port");
    ::close(fd);
    return ntohs(address.sin_port);
}

// A TCP client of the daemon's NMEA server, reading whole lines.
class NmeaClient {
public:
    explicit NmeaClient(int port, int receive_buffer = 0) {
        fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
        if (receive_buffer > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);
        sockaddr_in address{};
        address.sin_family = AF_INET;
        address.sin_port = htons(static_cast<std::uint16_t>(port));
        address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        if (::connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0)
            throw std::runtime_error(fmt::format("cannot connect to 127.0.0.1:{}", port));
    }
    ~NmeaClient() { ::close(fd_); }
    void send_text(const std::string& text) const {
        if (::send(fd_, text.data(), text.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(text.size()))
            throw std::runtime_error("cannot send to the NMEA server");
    }
    NmeaClient(const NmeaClient&) = delete;
    NmeaClient& operator=(const NmeaClient&) = delete;

    // The next line (CR LF removed); nullopt on timeout or at the end of the stream.
    std::optional<std::string> line(std::chrono::milliseconds timeout) {
        const auto deadline = Clock::now() + timeout;
        for (;;) {
            if (const auto end = buffer_.find("\r\n"); end != std::string::npos) {
                std::string line = buffer_.substr(0, end);
                buffer_.erase(0, end + 2);
                return line;
            }
            if (closed_) return std::nullopt;
            const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
            if (left <= 0ms) return std::nullopt;
            pollfd p{fd_, POLLIN, 0};
            if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
            char chunk[4096];
            const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
            if (n <= 0) closed_ = true;
            else buffer_.append(chunk, static_cast<std::size_t>(n));
        }
    }
    // Reads everything until the server closes the connection: true if it did within `timeout`.
    bool closed_by_server(std::chrono::milliseconds timeout) {
        while (line(timeout)) {
        }
        return closed_;
    }

private:
    int fd_ = -1;
    std::string buffer_;
    bool closed_ = false;
};

// The numeric field of a sentence "$HCHDT,123.4,T*hh" whose type is `type`; nullopt otherwise.
std::optional<double> first_field(const std::string& sentence, const std::string& type) {
    if (sentence.size() < 7 || sentence.compare(3, 3, type) != 0) return std::nullopt;
    const auto comma = sentence.find(',', 7);
    return std::stod(sentence.substr(7, comma - 7));
}

// Checks a sentence's frame: "$", the body, "*", the XOR of the body in upper-case hex, at most
// 80 characters without CR LF. Returns what is wrong, or "".
std::string frame_problem(const std::string& sentence) {
    const auto star = sentence.rfind('*');
    if (sentence.empty() || sentence[0] != '$' || star == std::string::npos || star + 3 != sentence.size())
        return "not framed: " + sentence;
    unsigned sum = 0;
    for (std::size_t i = 1; i < star; ++i) sum ^= static_cast<unsigned char>(sentence[i]);
    if (fmt::format("{:02X}", sum) != sentence.substr(star + 1)) return "bad checksum: " + sentence;
    if (sentence.size() + 2 > 82) return "over 82 characters: " + sentence;
    return {};
}

int tcp_port_from_log(DaemonFixture& daemon) {
    static const std::regex serving(R"(NMEA: serving TCP clients on 127\.0\.0\.1:(\d+))");
    int port = 0;
    eventually(
        [&] {
            std::smatch m;
            const std::string log = daemon.daemon_log();
            if (!std::regex_search(log, m, serving)) return false;
            port = std::stoi(m[1]);
            return true;
        },
        10s);
    if (port == 0) throw std::runtime_error("the daemon did not say where it serves NMEA; its log:\n" + daemon.daemon_log());
    return port;
}

// The board held still at a heading, so that one sample's values repeat over many sentences.
const std::vector<std::string> kStill{"spin 0", "heading 123"};

TEST(DbusNmea, EachHdtSentenceIsTheTrueHeadingOfTheSampleTheDaemonPublishes) {
    // One sample a second, ten sentence sets a second: between two GetSample calls that return
    // the same sample, every HDT sent is that sample's TrueHeading to a tenth of a degree.
    DaemonFixture daemon(sim_options("[Sensor]\nSampleRate=1\n[Compass]\nDeclination=-4.25\n[Nmea]\nTcp=127.0.0.1:0\n",
                                     kStill));
    NmeaClient client(tcp_port_from_log(daemon));
    int windows_checked = 0;
    for (int attempt = 0; attempt < 20 && windows_checked < 2; ++attempt) {
        const Client::Sample before = daemon.client().get_sample();
        std::vector<std::string> sentences;
        for (int i = 0; i < 8; ++i)
            if (auto line = client.line(2s)) sentences.push_back(*line);
        const Client::Sample after = daemon.client().get_sample();
        if (before.timestamp_usec != after.timestamp_usec) continue;  // a new sample came in between
        int hdt = 0;
        for (const std::string& s : sentences) {
            EXPECT_EQ(frame_problem(s), "");
            if (const auto heading = first_field(s, "HDT")) {
                ++hdt;
                EXPECT_NEAR(*heading, std::round(before.true_heading * 10) / 10, 0.051) << s;
            }
            if (const auto heading = first_field(s, "HDG")) {
                EXPECT_NEAR(*heading, std::round(before.heading * 10) / 10, 0.051) << s;
                EXPECT_THAT(s, HasSubstr(",,,4.3,W*")) << "the declination as the variation, west";
            }
        }
        EXPECT_GE(hdt, 2) << "HDG and HDT alternate (no gyroscope, no accelerometer on plain sim)";
        ++windows_checked;
    }
    EXPECT_EQ(windows_checked, 2) << "no window of 8 sentences within one sample in 20 attempts";
}

TEST(DbusNmea, WithoutAKnownDeclinationThereIsNoHdtAndHdgLeavesTheVariationEmpty) {
    DaemonFixture daemon(sim_options("[Nmea]\nTcp=127.0.0.1:0\nSentences=HDG HDT\n", kStill));
    NmeaClient client(tcp_port_from_log(daemon));
    for (int i = 0; i < 10; ++i) {
        const auto line = client.line(3s);
        ASSERT_TRUE(line) << "the output stopped";
        EXPECT_EQ(frame_problem(*line), "");
        EXPECT_THAT(*line, ::testing::StartsWith("$HCHDG,")) << "only HDG: the true heading is not known";
        EXPECT_THAT(*line, HasSubstr(",,,,*")) << "no variation fields";
    }
}

// gpsd and gpspipe from Debian (gpsd, gpsd-clients): gpsd reads the daemon's datagrams as an
// NMEA device and serves JSON on its own port.
class Gpsd {
public:
    Gpsd(const TempDir& dir, int udp_port) : port_(free_port(SOCK_STREAM)), log_(dir.file("gpsd.log")) {
        gpsd_ = std::make_unique<Process>(
            std::vector<std::string>{"gpsd", "-N", "-n", "-F", dir.file("gpsd.sock"), "-S", std::to_string(port_),
                                     fmt::format("udp://127.0.0.1:{}", udp_port)},
            log_);
        pipe_log_ = dir.file("gpspipe.out");
    }
    // Starts gpspipe -w (again, until gpsd is up) and waits until `count` ATT reports came.
    std::vector<double> att_headings(std::size_t count, std::chrono::milliseconds timeout) {
        std::vector<double> headings;
        static const std::regex att(R"re("class":"ATT".*"heading":([0-9.]+))re");
        eventually(
            [&] {
                if (!pipe_ || !pipe_->running()) {
                    write_text(pipe_log_, "");
                    pipe_ = std::make_unique<Process>(
                        std::vector<std::string>{"gpspipe", "-w", fmt::format("127.0.0.1:{}", port_)}, pipe_log_);
                }
                headings.clear();
                std::istringstream lines(read_text(pipe_log_));
                for (std::string line; std::getline(lines, line);) {
                    std::smatch m;
                    if (std::regex_search(line, m, att)) headings.push_back(std::stod(m[1]));
                }
                return headings.size() >= count;
            },
            timeout);
        return headings;
    }
    std::string log() const { return read_text(log_); }

private:
    int port_;
    std::string log_;
    std::string pipe_log_;
    std::unique_ptr<Process> gpsd_;
    std::unique_ptr<Process> pipe_;
};

TEST(DbusNmea, RealGpsdReportsEachHdtAsTheAttitudeHeadingOfTheSentenceSent) {
    // UDP to gpsd and TCP to this test at once: each tick sends the same sentences to both.
    const int udp_port = free_port(SOCK_DGRAM);
    DaemonFixture daemon(sim_options(fmt::format("[Sensor]\nSampleRate=5\n[Compass]\nDeclination=7.5\n"
                                                 "[Nmea]\nUdp=127.0.0.1:{}\nTcp=127.0.0.1:0\nRate=10\n",
                                                 udp_port),
                                     {"spin 20"}));
    NmeaClient client(tcp_port_from_log(daemon));
    Gpsd gpsd(daemon.dir(), udp_port);
    const std::vector<double> reported = gpsd.att_headings(15, 20s);
    ASSERT_GE(reported.size(), 15u) << "gpsd's log:\n" << gpsd.log();
    // Every heading gpsd reported was sent as an HDT (to its 0.1 degree): read what was sent so far.
    std::set<long> sent_tenths;
    const auto deadline = Clock::now() + 5s;
    std::size_t matched = 0;
    for (double heading : reported) {
        const long tenths = std::lround(heading * 10);
        while (!sent_tenths.contains(tenths) && Clock::now() < deadline)
            if (const auto line = client.line(1s))
                if (const auto sent = first_field(*line, "HDT")) sent_tenths.insert(std::lround(*sent * 10));
        EXPECT_TRUE(sent_tenths.contains(tenths)) << "gpsd reported " << heading << ", never sent as HDT";
        EXPECT_NEAR(heading * 10, static_cast<double>(tenths), 1e-6) << "gpsd keeps the sentence's tenth";
        matched += sent_tenths.contains(tenths) ? 1 : 0;
    }
    EXPECT_EQ(matched, reported.size());
    // The board turns at 20 deg/s: the headings change, so this compares values, not one constant.
    EXPECT_GE(std::set<double>(reported.begin(), reported.end()).size(), 5u);
    // And the D-Bus TrueHeading now is near gpsd's newest (0.2 s of turning, the sample period and noise).
    const double now = daemon.client().get_double("TrueHeading");
    EXPECT_LT(std::abs(heading_difference(gpsd.att_headings(1, 5s).back(), now)), 15.0);
}

// The numeric fields of an XDR "$HCXDR,A,p,D,PTCH,A,r,D,ROLL*hh": pitch and roll.
std::optional<std::pair<double, double>> pitch_and_roll(const std::string& sentence) {
    static const std::regex xdr(R"(^\$HCXDR,A,(-?[0-9.]+),D,PTCH,A,(-?[0-9.]+),D,ROLL\*)");
    std::smatch m;
    if (!std::regex_search(sentence, m, xdr)) return std::nullopt;
    return std::pair{std::stod(m[1]), std::stod(m[2])};
}

TEST(DbusNmea, OnAGy87RotAndXdrCarryTheRateOfTurnPitchAndRollTheDaemonPublishes) {
    // The simulated GY-87 (MPU6050 beside the HMC5883L) tilted and turning at 12 deg/s.
    DaemonOptions options = sim_options("[Compass]\nDeclination=0\n[Nmea]\nTcp=127.0.0.1:0\nSentences=ROT XDR\n",
                                        {"tilt 8 -5", "spin 12"});
    options.device = "sim:gy87";
    DaemonFixture daemon(options);
    NmeaClient client(tcp_port_from_log(daemon));
    // The filter settles on the attitude first: wait for its rate of turn to reach the spin.
    ASSERT_TRUE(eventually([&] { return std::abs(daemon.client().get_double("RateOfTurn") - 12.0) < 1.0; }, 15s))
        << "RateOfTurn " << daemon.client().get_double("RateOfTurn");
    int rot = 0, xdr = 0;
    for (int i = 0; i < 20; ++i) {
        const auto line = client.line(3s);
        ASSERT_TRUE(line) << "the output stopped";
        EXPECT_EQ(frame_problem(*line), "");
        if (const auto rate = first_field(*line, "ROT")) {
            ++rot;
            EXPECT_NEAR(*rate, daemon.client().get_double("RateOfTurn") * 60.0, 60.0) << "degrees a minute: " << *line;
            EXPECT_THAT(*line, ::testing::EndsWith(",A*" + line->substr(line->size() - 2)));
        }
        if (const auto angles = pitch_and_roll(*line)) {
            ++xdr;
            EXPECT_NEAR(angles->first, daemon.client().get_double("Pitch"), 1.0) << *line;
            EXPECT_NEAR(angles->second, daemon.client().get_double("Roll"), 1.0) << *line;
        }
    }
    EXPECT_GE(rot, 8);
    EXPECT_GE(xdr, 8);
    EXPECT_GT(std::abs(daemon.client().get_double("Pitch")) + std::abs(daemon.client().get_double("Roll")), 5.0)
        << "the board is tilted: the values compared are not zeros";
}

TEST(DbusNmea, AClientThatStopsReadingIsDroppedWhileTheSamplesKeepTheirRate) {
    DaemonFixture daemon(sim_options("[Sensor]\nSampleRate=30\n[Compass]\nDeclination=1\n[Nmea]\nTcp=127.0.0.1:0\nRate=50\n"
                                     "Sentences=HDG HDM HDT\n"));
    const int port = tcp_port_from_log(daemon);
    NmeaClient stuck(port, 1024);  // never reads: its small receive buffer fills first
    NmeaClient reader(port);
    const std::uint64_t first_sample = daemon.client().get_sample().timestamp_usec;
    const auto start = Clock::now();
    auto longest_gap = 0ms;
    auto last_line = Clock::now();
    bool dropped = false;
    while (!dropped && Clock::now() - start < 20s) {
        ASSERT_TRUE(reader.line(2s)) << "the reading client stopped receiving";
        const auto now = Clock::now();
        longest_gap = std::max(longest_gap, std::chrono::duration_cast<std::chrono::milliseconds>(now - last_line));
        last_line = now;
        dropped = daemon.daemon_log().find("dropped: it ") != std::string::npos;
    }
    ASSERT_TRUE(dropped) << "the stuck client was not dropped in 20 s; the log:\n" << daemon.daemon_log();
    EXPECT_TRUE(stuck.closed_by_server(5s)) << "the dropped client's connection is closed";
    const auto elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    const std::uint64_t last_sample = daemon.client().get_sample().timestamp_usec;
    const double sample_rate = daemon.client().get_double("SampleRate");
    EXPECT_GT(static_cast<double>(last_sample - first_sample) / 1e6, elapsed - 1.0) << "the samples kept coming";
    EXPECT_GT(sample_rate, 25.0) << "SampleRate=30 held while a client was stuck";
    EXPECT_LT(longest_gap, 1000ms) << "the reading client was never held up by the stuck one";
}

TEST(DbusNmea, MoreClientsThanMaxClientsAreClosedAtOnceAndTheOthersKeepReceiving) {
    DaemonFixture daemon(sim_options("[Compass]\nDeclination=1\n[Nmea]\nTcp=127.0.0.1:0\nMaxClients=2\n"));
    const int port = tcp_port_from_log(daemon);
    NmeaClient first(port), second(port);
    ASSERT_TRUE(first.line(3s));
    ASSERT_TRUE(second.line(3s));
    NmeaClient third(port);
    EXPECT_TRUE(third.closed_by_server(3s)) << "a third client is closed at once";
    EXPECT_TRUE(std::regex_search(daemon.daemon_log(),
                                  std::regex(R"(NMEA: TCP client 127\.0\.0\.1:\d+ refused: 2 clients already \(MaxClients=\))")))
        << "the refused client named by its address and port; the log:\n" << daemon.daemon_log();
    for (int i = 0; i < 5; ++i) {
        EXPECT_TRUE(first.line(3s));
        EXPECT_TRUE(second.line(3s));
    }
}

TEST(DbusNmea, AClientThatSendsSentencesItselfIsReadAndKeepsReceiving) {
    // OpenCPN and multiplexers may write their own sentences to a TCP source: not for us, but
    // no reason to drop them.
    DaemonFixture daemon(sim_options("[Compass]\nDeclination=1\n[Nmea]\nTcp=127.0.0.1:0\n"));
    NmeaClient client(tcp_port_from_log(daemon));
    ASSERT_TRUE(client.line(3s));
    for (int i = 0; i < 5; ++i) {
        client.send_text("$IIHDT,123.4,T*1F\r\n$IIMWV,214.8,R,0.1,K,A*28\r\n");
        ASSERT_TRUE(client.line(3s)) << "dropped after it wrote; the log:\n" << daemon.daemon_log();
    }
    EXPECT_THAT(daemon.daemon_log(), ::testing::Not(HasSubstr("dropped")));
}

TEST(DbusNmea, APortAlreadyTakenIsLoggedAndTheCompassRunsOnWithoutNmea) {
    const int port = free_port(SOCK_STREAM);
    const int holder = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<std::uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::bind(holder, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
    ASSERT_EQ(::listen(holder, 1), 0);
    DaemonFixture daemon(sim_options(fmt::format("[Nmea]\nTcp=127.0.0.1:{}\n", port)));
    const std::string log = daemon.daemon_log();
    const std::string words =
        fmt::format("no NMEA output: [Nmea] Tcp=: cannot listen on 127.0.0.1:{}: Address already in use\n", port);
    EXPECT_THAT(log, HasSubstr(words)) << "the cause alone: the systemd drop-in's hint is for a forbidden network";
    EXPECT_TRUE(std::isfinite(daemon.client().get_double("Heading"))) << "the compass itself runs";
    ::close(holder);
}

TEST(DbusNmea, AReloadStartsTheOutputTheNewConfigNames) {
    DaemonFixture daemon(sim_options(""));
    EXPECT_THAT(daemon.daemon_log(), ::testing::Not(HasSubstr("NMEA")));
    daemon.write_config("[Nmea]\nTcp=127.0.0.1:0\n");
    daemon.reload();
    NmeaClient client(tcp_port_from_log(daemon));
    const auto line = client.line(3s);
    ASSERT_TRUE(line);
    EXPECT_THAT(*line, ::testing::StartsWith("$HCHDG,"));
}

}  // namespace
}  // namespace magcald::testing
