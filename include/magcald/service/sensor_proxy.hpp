// iio-sensor-proxy's compass interface, served by magcald ([Compat] SensorProxy=yes), so that
// geoclue (and anything else written for iio-sensor-proxy) reads magcald's heading:
//   name net.hadess.SensorProxy on the daemon's own bus connection,
//   /net/hadess/SensorProxy/Compass  net.hadess.SensorProxy.Compass: HasCompass b, CompassHeading d
//                                    (degrees clockwise from magnetic north; -1 when unknown),
//                                    ClaimCompass(), ReleaseCompass() per client;
//   /net/hadess/SensorProxy          net.hadess.SensorProxy: no accelerometer, no light sensor, no
//                                    proximity sensor, their Claim and Release methods no-ops
//                                    (monitor-sensor claims all three first and gives up on a failure).
// Claims are kept per client (its unique bus name), at most kMaxCompassClaims; a client that leaves
// the bus loses its claim. Unlike iio-sensor-proxy (which reads its sensor only while claimed)
// the changes of both properties are announced whether or not a client claims: magcald samples
// anyway, and geoclue claims once, so after a restart of magcald (which forgets the claims) it
// would otherwise hear of no change again. The claims are kept for compatibility (and bounded).
// docs/integrations.md has the whole story (the policy, geoclue, a real iio-sensor-proxy owning
// the name).
#pragma once

#include "magcald/service/published_state.hpp"
#include "magcald/service/sd_handles.hpp"
#include "magcald/service/signal_limiter.hpp"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <set>
#include <string>

namespace magcald::service {

inline constexpr const char* kSensorProxyBusName = "net.hadess.SensorProxy";
inline constexpr const char* kSensorProxyPath = "/net/hadess/SensorProxy";
inline constexpr const char* kSensorProxyInterface = "net.hadess.SensorProxy";
inline constexpr const char* kCompassPath = "/net/hadess/SensorProxy/Compass";
inline constexpr const char* kCompassInterface = "net.hadess.SensorProxy.Compass";
// Clients holding a claim at once: each is a few dozen bytes, and a local user cannot make the
// daemon keep more. geoclue is one client; monitor-sensor another.
inline constexpr std::size_t kMaxCompassClaims = 64;

// What the compass interface shows for the daemon's state (pure).
struct CompassView {
    bool has_compass = false;   // a magnetometer answers: State running, disturbed or saturated
    double heading_deg = -1.0;  // the magnetic Heading in [0, 360); -1 while there is none
    bool operator==(const CompassView&) const = default;
};
CompassView compass_view(const PublishedState& state);

// Why RequestName for kSensorProxyBusName failed, in words, for sd-bus's error r (a negative
// errno): owned by another program (`owner` names it, and is asked only then), refused by the
// bus policy (EACCES or EPERM: `user` is the one magcald runs as), or anything else as
// strerror gives it; each saying that magcald's own interface is served regardless (pure).
std::string name_refusal_words(int r, const std::function<std::string()>& owner, const std::string& user);

class SensorProxy {
public:
    // Registers both objects, watches clients leaving, then asks for the name. Never throws:
    // when the name is owned by another program (a real iio-sensor-proxy), the bus policy
    // refuses it, or anything else fails, it logs an error that says so (naming the owner) and
    // returns null; magcald's own interface is not affected.
    static std::unique_ptr<SensorProxy> start(sd_bus* bus, sd_event* event, const PublishedState& state,
                                              double signal_rate_hz);
    ~SensorProxy();  // releases the name
    SensorProxy(const SensorProxy&) = delete;
    SensorProxy& operator=(const SensorProxy&) = delete;

    // New values: a change is announced at most signal_rate_hz times a second.
    void publish(const PublishedState& state);
    void set_signal_rate(double signal_rate_hz) { limiter_.set_rate(signal_rate_hz); }
    std::size_t claims() const { return claimants_.size(); }

private:
    SensorProxy(sd_bus* bus, sd_event* event, const PublishedState& state, double signal_rate_hz);
    void register_objects();
    // Why the name cannot be ours, in words (empty when it is now ours).
    std::string request_name();
    std::string describe_owner();

    static int get_compass_property(sd_bus* bus, const char* path, const char* interface, const char* property,
                                    sd_bus_message* reply, void* userdata, sd_bus_error* error);
    static int get_main_property(sd_bus* bus, const char* path, const char* interface, const char* property,
                                 sd_bus_message* reply, void* userdata, sd_bus_error* error);
    static int method_claim_compass(sd_bus_message* m, void* userdata, sd_bus_error* error);
    static int method_release_compass(sd_bus_message* m, void* userdata, sd_bus_error* error);
    static int method_no_op(sd_bus_message* m, void* userdata, sd_bus_error* error);
    static int on_name_owner_changed(sd_bus_message* m, void* userdata, sd_bus_error* error);
    static int on_signal_timer(sd_event_source* source, std::uint64_t usec, void* userdata);

    int claim(sd_bus_message* m, sd_bus_error* error);
    int release(sd_bus_message* m, sd_bus_error* error);
    bool change_pending() const;
    void schedule();
    void emit();
    std::uint64_t now_usec() const;

    sd_bus* bus_;
    sd_event* event_;
    CompassView current_;
    CompassView announced_;  // as last announced
    double sample_rate_hz_ = 0.0;
    bool owns_name_ = false;
    std::set<std::string> claimants_;  // unique names
    SignalLimiter limiter_;
    EventSourcePtr signal_timer_;
    SlotPtr compass_slot_;
    SlotPtr main_slot_;
    SlotPtr owner_watch_;
};

}  // namespace magcald::service
