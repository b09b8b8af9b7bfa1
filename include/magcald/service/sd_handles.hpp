// RAII over the C handles of sd-bus and sd-event: unique_ptr with small deleters, so a
// handle is released exactly once on every path (including exceptions).
#pragma once

#include <systemd/sd-bus.h>
#include <systemd/sd-event.h>

#include <memory>

namespace magcald::service {

struct BusUnref {
    // flush_close_unref: queued messages (a last PropertiesChanged, a reply) go out first.
    void operator()(sd_bus* bus) const { sd_bus_flush_close_unref(bus); }
};
struct EventUnref {
    void operator()(sd_event* event) const { sd_event_unref(event); }
};
struct EventSourceUnref {
    // disable_unref: the callback can never fire again once the owner is gone, even if
    // the loop still holds a reference.
    void operator()(sd_event_source* source) const { sd_event_source_disable_unref(source); }
};
struct SlotUnref {
    void operator()(sd_bus_slot* slot) const { sd_bus_slot_unref(slot); }
};
struct MessageUnref {
    void operator()(sd_bus_message* message) const { sd_bus_message_unref(message); }
};
struct CredsUnref {
    void operator()(sd_bus_creds* creds) const { sd_bus_creds_unref(creds); }
};

using BusPtr = std::unique_ptr<sd_bus, BusUnref>;
using EventPtr = std::unique_ptr<sd_event, EventUnref>;
using EventSourcePtr = std::unique_ptr<sd_event_source, EventSourceUnref>;
using SlotPtr = std::unique_ptr<sd_bus_slot, SlotUnref>;
using MessagePtr = std::unique_ptr<sd_bus_message, MessageUnref>;
using CredsPtr = std::unique_ptr<sd_bus_creds, CredsUnref>;

// Takes a new reference to a message we did not create (e.g. the one a handler is given),
// so it can be kept past the handler (asynchronous replies).
inline MessagePtr ref_message(sd_bus_message* message) { return MessagePtr(sd_bus_message_ref(message)); }

}  // namespace magcald::service
