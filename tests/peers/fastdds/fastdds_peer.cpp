// eProsima Fast DDS peer for aerofed's interop tests (tests/fastdds_interop.rs).
//
// Built by tests/peers/fastdds/build.sh against Debian's libfastrtps-dev (Fast DDS 2.9),
// with the types generated at build time from idl/ by `fastddsgen -cs -typeros2`
// (keyed), or from a copy of the IDL with every @key removed (keyless, as a ROS 2
// Humble node registers the types). Nothing generated is committed.
//
// It joins domain --domain on loopback only (UDPv4 limited to 127.0.0.1, initial peer
// 127.0.0.1), reads every stream topic and the acknowledgements, and reports on stdout,
// one JSON object a line (every line has "event", "t" = s since the peer started and
// "wall_ns" = ns since the Unix epoch):
//
//   ready         {guid}
//   participant   {status: discovered|changed|removed|dropped, guid, name}
//   matched       {topic, side: reader|writer, count}   (a remote endpoint matched / left)
//   aircraft      {handle, key_hash, entity_id, marking, sim_time_ns, is_frozen,
//                  pos: [x,y,z] ECEF m, ori: [psi,theta,phi] rad, vel: [x,y,z]}
//   flight_data   {handle, key_hash, entity_id, sim_time_ns, lat_deg, lon_deg, alt_msl_m,
//                  heading_rad, pitch_rad, roll_rad, tas_mps, elevator_rad, aileron_right_rad,
//                  rudder_rad, throttle: not on the wire; engine_rpm[0]}
//   atmosphere    {handle, entity_id, sim_time_ns, temperature_k, pressure_pa}
//   acknowledge   {originating_entity, receiving_entity, request_id, acknowledge_flag,
//                  response_flag}
//   dispose       {topic, handle, state: disposed|no_writers, known: whether a sample of
//                  this handle was seen, entity_id (of that sample, if known),
//                  get_key_value: the return code of DataReader::get_key_value}
//   sent          {what, ok}
//   error         {message}
//
// Commands on stdin, one a line (stdin EOF or "quit": exit 0):
//   pilot SITE APP ENT SEQ ROLL PITCH PEDALS THROTTLE     PilotInput (throttle to all 4)
//   autopilot SITE APP ENT SEQ HDG_ON HDG_RAD ALT_ON ALT_M SPD_ON SPD_MPS VS_ON VS_MPS
//                                                         AutopilotCommand (TAS)
//   freeze SITE APP ENT REQ                               StopFreeze (reason recess,
//                                                         keep publishing)
//   resume SITE APP ENT REQ                               StartResume (at once)
//   remove SITE APP ENT REQ                               RemoveEntity
// The originating entity of the SIMAN requests is 1.1.1.
//
// Options: --domain N (required), --prefix P (DDS topic prefix of the keyed stream and
// command topics: rt/fom, or rt/fom_keyless for the keyless mirrors), --timeout S
// (exit 3 after S seconds), --depth N (reader history).
//
// QoS as /work/shared/design/object-model.md: stream readers BEST_EFFORT VOLATILE
// (match any writer); the acknowledge reader RELIABLE VOLATILE; writers RELIABLE;
// autopilot/stop_freeze/start_resume writers TRANSIENT_LOCAL (their readers are);
// pilot_input and remove_entity writers VOLATILE.

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "AcknowledgePubSubTypes.h"
#include "AircraftPubSubTypes.h"
#include "AtmosphereSamplePubSubTypes.h"
#include "AutopilotCommandPubSubTypes.h"
#include "FlightDataPubSubTypes.h"
#include "PilotInputPubSubTypes.h"
#include "RemoveEntityPubSubTypes.h"
#include "StartResumePubSubTypes.h"
#include "StopFreezePubSubTypes.h"

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::GUID_t;
using eprosima::fastrtps::rtps::GuidPrefix_t;
using eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
namespace msg = aerofed_msgs::msg;

namespace {

const auto START = std::chrono::steady_clock::now();
std::mutex out_mutex;

double elapsed_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - START).count();
}

long long wall_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
}

// One JSON line: `body` is the object's members after "event" (may be empty).
void emit(const std::string& event, const std::string& body) {
    char head[160];
    std::snprintf(head, sizeof head, "{\"event\":\"%s\",\"t\":%.6f,\"wall_ns\":%lld", event.c_str(),
                  elapsed_s(), wall_ns());
    std::lock_guard<std::mutex> lock(out_mutex);
    std::string line = head;
    if (!body.empty()) {
        line += ",";
        line += body;
    }
    line += "}\n";
    std::fwrite(line.data(), 1, line.size(), stdout);
    std::fflush(stdout);
}

std::string jstr(const std::string& s) {
    std::string o = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') {
            o += '\\';
            o += c;
        } else if (static_cast<unsigned char>(c) < 0x20) {
            char b[8];
            std::snprintf(b, sizeof b, "\\u%04x", c);
            o += b;
        } else {
            o += c;
        }
    }
    return o + "\"";
}

std::string num(double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
}

std::string hex(const unsigned char* v, size_t n) {
    std::string o;
    char b[4];
    for (size_t i = 0; i < n; ++i) {
        std::snprintf(b, sizeof b, "%02x", v[i]);
        o += b;
    }
    return o;
}

std::string handle_hex(const InstanceHandle_t& h) {
    return hex(h.value, 16);
}

std::string guid_hex(const GUID_t& g) {
    return hex(g.guidPrefix.value, 12) + "." + hex(g.entityId.value, 4);
}

std::string entity_json(const msg::EntityIdentifier& e) {
    return "{\"site\":" + std::to_string(e.site()) + ",\"application\":" +
           std::to_string(e.application()) + ",\"entity\":" + std::to_string(e.entity()) + "}";
}

msg::EntityIdentifier entity(unsigned site, unsigned app, unsigned ent) {
    msg::EntityIdentifier e;
    e.site(static_cast<uint16_t>(site));
    e.application(static_cast<uint16_t>(app));
    e.entity(static_cast<uint16_t>(ent));
    return e;
}

class ParticipantEvents : public DomainParticipantListener {
public:
    void on_participant_discovery(DomainParticipant*, ParticipantDiscoveryInfo&& info) override {
        const char* status = "unknown";
        switch (info.status) {
            case ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT: status = "discovered"; break;
            case ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT: status = "changed"; break;
            case ParticipantDiscoveryInfo::REMOVED_PARTICIPANT: status = "removed"; break;
            case ParticipantDiscoveryInfo::DROPPED_PARTICIPANT: status = "dropped"; break;
        }
        emit("participant", std::string("\"status\":\"") + status + "\",\"guid\":" +
                                jstr(guid_hex(info.info.m_guid)) + ",\"name\":" +
                                jstr(info.info.m_participantName.to_string()));
    }
};

class MatchEvents : public DataReaderListener, public DataWriterListener {
public:
    explicit MatchEvents(std::string topic) : topic_(std::move(topic)) {}
    void on_subscription_matched(DataReader*, const SubscriptionMatchedStatus& s) override {
        emit("matched", "\"topic\":" + jstr(topic_) + ",\"side\":\"reader\",\"count\":" +
                            std::to_string(s.current_count));
    }
    void on_publication_matched(DataWriter*, const PublicationMatchedStatus& s) override {
        emit("matched", "\"topic\":" + jstr(topic_) + ",\"side\":\"writer\",\"count\":" +
                            std::to_string(s.current_count));
    }
    void on_requested_incompatible_qos(DataReader*, const RequestedIncompatibleQosStatus& s) override {
        emit("incompatible_qos", "\"topic\":" + jstr(topic_) + ",\"side\":\"reader\",\"policy\":" +
                                     std::to_string(s.last_policy_id));
    }
    void on_offered_incompatible_qos(DataWriter*, const OfferedIncompatibleQosStatus& s) override {
        emit("incompatible_qos", "\"topic\":" + jstr(topic_) + ",\"side\":\"writer\",\"policy\":" +
                                     std::to_string(s.last_policy_id));
    }

private:
    std::string topic_;
};

// The key hash the type computes for a sample (what the instance handle should be).
template <typename PubSub, typename T>
std::string key_hash_of(PubSub& type, T& sample) {
    InstanceHandle_t h;
    if (!type.getKey(&sample, &h, false)) {
        return "null";
    }
    return jstr(handle_hex(h));
}

struct Peer {
    DomainParticipant* dp = nullptr;
    Publisher* pub = nullptr;
    Subscriber* sub = nullptr;
    std::vector<MatchEvents*> listeners;
    std::map<std::string, std::string> known;  // handle -> entity_id JSON, per topic+handle

    Topic* topic(const std::string& name, TypeSupport& ts) {
        ts.register_type(dp);
        Topic* t = dp->create_topic(name, ts.get_type_name(), TOPIC_QOS_DEFAULT);
        if (t == nullptr) {
            emit("error", "\"message\":" + jstr("create_topic " + name));
            std::exit(2);
        }
        return t;
    }

    DataReader* reader(const std::string& name, TypeSupport& ts, bool reliable, int depth) {
        DataReaderQos q = DATAREADER_QOS_DEFAULT;
        q.reliability().kind = reliable ? RELIABLE_RELIABILITY_QOS : BEST_EFFORT_RELIABILITY_QOS;
        q.durability().kind = VOLATILE_DURABILITY_QOS;
        q.history().kind = KEEP_LAST_HISTORY_QOS;
        q.history().depth = depth;
        auto* l = new MatchEvents(name);
        listeners.push_back(l);
        StatusMask mask = StatusMask::subscription_matched() << StatusMask::requested_incompatible_qos();
        DataReader* r = sub->create_datareader(topic(name, ts), q, l, mask);
        if (r == nullptr) {
            emit("error", "\"message\":" + jstr("create_datareader " + name));
            std::exit(2);
        }
        return r;
    }

    DataWriter* writer(const std::string& name, TypeSupport& ts, bool transient_local, int depth) {
        DataWriterQos q = DATAWRITER_QOS_DEFAULT;
        q.reliability().kind = RELIABLE_RELIABILITY_QOS;
        q.durability().kind = transient_local ? TRANSIENT_LOCAL_DURABILITY_QOS : VOLATILE_DURABILITY_QOS;
        q.history().kind = KEEP_LAST_HISTORY_QOS;
        q.history().depth = depth;
        auto* l = new MatchEvents(name);
        listeners.push_back(l);
        StatusMask mask = StatusMask::publication_matched() << StatusMask::offered_incompatible_qos();
        DataWriter* w = pub->create_datawriter(topic(name, ts), q, l, mask);
        if (w == nullptr) {
            emit("error", "\"message\":" + jstr("create_datawriter " + name));
            std::exit(2);
        }
        return w;
    }

    // A dispose / no-writers notice (an invalid sample) on `topic`.
    void report_dispose(const std::string& topic_name, DataReader* r, const SampleInfo& info,
                        void* key_holder) {
        const std::string h = handle_hex(info.instance_handle);
        auto it = known.find(topic_name + "/" + h);
        ReturnCode_t rc = r->get_key_value(key_holder, info.instance_handle);
        const char* state = info.instance_state == NOT_ALIVE_DISPOSED_INSTANCE_STATE ? "disposed"
                            : info.instance_state == NOT_ALIVE_NO_WRITERS_INSTANCE_STATE
                                ? "no_writers"
                                : "alive";
        emit("dispose", "\"topic\":" + jstr(topic_name) + ",\"handle\":" + jstr(h) +
                            ",\"state\":\"" + state + "\",\"known\":" +
                            (it != known.end() ? "true" : "false") + ",\"entity_id\":" +
                            (it != known.end() ? it->second : std::string("null")) +
                            ",\"get_key_value\":" + std::to_string(rc()));
    }
};

std::deque<std::string> commands;
std::mutex commands_mutex;
std::atomic<bool> stdin_closed{false};

void read_stdin() {
    std::string line;
    while (std::getline(std::cin, line)) {
        std::lock_guard<std::mutex> lock(commands_mutex);
        commands.push_back(line);
    }
    stdin_closed = true;
}

[[noreturn]] void usage(const std::string& why) {
    std::fprintf(stderr, "fastdds_peer: %s\nusage: fastdds_peer --domain N [--prefix rt/fom] [--timeout S] [--depth N]\n",
                 why.c_str());
    std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
    int domain = -1;
    std::string prefix = "rt/fom";
    double timeout_s = 60.0;
    int depth = 64;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= argc) usage(a + " needs a value");
            return argv[++i];
        };
        if (a == "--domain") domain = std::atoi(value().c_str());
        else if (a == "--prefix") prefix = value();
        else if (a == "--timeout") timeout_s = std::atof(value().c_str());
        else if (a == "--depth") depth = std::atoi(value().c_str());
        else usage("unknown argument " + a);
    }
    if (domain < 0 || domain > 232) usage("--domain must be 0..232");
    if (depth < 1) usage("--depth must be positive");

    // Loopback only: UDPv4 on 127.0.0.1, the initial peer 127.0.0.1 (Fast DDS tries the
    // discovery ports of the first participant ids there). No SHM: RustDDS does not speak it.
    DomainParticipantQos pqos = PARTICIPANT_QOS_DEFAULT;
    pqos.name("aerofed_fastdds_peer");
    pqos.transport().use_builtin_transports = false;
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.push_back("127.0.0.1");
    pqos.transport().user_transports.push_back(udp);
    eprosima::fastrtps::rtps::Locator_t lo;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(lo, 127, 0, 0, 1);
    pqos.wire_protocol().builtin.initialPeersList.push_back(lo);

    ParticipantEvents participant_events;
    Peer p;
    p.dp = DomainParticipantFactory::get_instance()->create_participant(
        static_cast<DomainId_t>(domain), pqos, &participant_events);
    if (p.dp == nullptr) {
        emit("error", "\"message\":\"create_participant failed\"");
        return 2;
    }
    p.pub = p.dp->create_publisher(PUBLISHER_QOS_DEFAULT);
    p.sub = p.dp->create_subscriber(SUBSCRIBER_QOS_DEFAULT);

    TypeSupport aircraft_ts(new msg::AircraftPubSubType());
    TypeSupport flight_ts(new msg::FlightDataPubSubType());
    TypeSupport atmo_ts(new msg::AtmosphereSamplePubSubType());
    TypeSupport ack_ts(new msg::AcknowledgePubSubType());
    TypeSupport pilot_ts(new msg::PilotInputPubSubType());
    TypeSupport ap_ts(new msg::AutopilotCommandPubSubType());
    TypeSupport freeze_ts(new msg::StopFreezePubSubType());
    TypeSupport resume_ts(new msg::StartResumePubSubType());
    TypeSupport remove_ts(new msg::RemoveEntityPubSubType());
    msg::AircraftPubSubType aircraft_type;
    msg::FlightDataPubSubType flight_type;

    const std::string t_aircraft = prefix + "/aircraft";
    const std::string t_flight = prefix + "/flight_data";
    const std::string t_atmo = prefix + "/atmosphere";
    DataReader* aircraft_r = p.reader(t_aircraft, aircraft_ts, false, depth);
    DataReader* flight_r = p.reader(t_flight, flight_ts, false, depth);
    DataReader* atmo_r = p.reader(t_atmo, atmo_ts, false, depth);
    // The SIMAN interactions have no key: the same topics serve keyed and keyless peers.
    DataReader* ack_r = p.reader("rt/fom/acknowledge", ack_ts, true, 100);
    DataWriter* pilot_w = p.writer(prefix + "/pilot_input", pilot_ts, false, 8);
    DataWriter* ap_w = p.writer(prefix + "/autopilot", ap_ts, true, 8);
    DataWriter* freeze_w = p.writer("rt/fom/stop_freeze", freeze_ts, true, 8);
    DataWriter* resume_w = p.writer("rt/fom/start_resume", resume_ts, true, 8);
    DataWriter* remove_w = p.writer("rt/fom/remove_entity", remove_ts, false, 100);

    emit("ready", "\"guid\":" + jstr(guid_hex(p.dp->guid())) + ",\"prefix\":" + jstr(prefix) +
                      ",\"aircraft_keyed\":" + (aircraft_type.m_isGetKeyDefined ? "true" : "false"));

    std::thread(read_stdin).detach();
    msg::Aircraft a;
    msg::FlightData fd;
    msg::AtmosphereSample atmo;
    msg::Acknowledge ack;
    SampleInfo info;
    int exit_code = 0;
    while (true) {
        if (elapsed_s() > timeout_s) {
            emit("timeout", "");
            exit_code = 3;
            break;
        }
        bool busy = false;
        while (aircraft_r->take_next_sample(&a, &info) == ReturnCode_t::RETCODE_OK) {
            busy = true;
            if (!info.valid_data) {
                p.report_dispose("aircraft", aircraft_r, info, &a);
                continue;
            }
            const std::string h = handle_hex(info.instance_handle);
            const std::string id = entity_json(a.entity_id());
            p.known["aircraft/" + h] = id;
            const auto& w = a.world_location_ecef_m();
            const auto& o = a.orientation();
            const auto& v = a.velocity_ecef_mps();
            emit("aircraft",
                 "\"handle\":" + jstr(h) + ",\"key_hash\":" + key_hash_of(aircraft_type, a) +
                     ",\"entity_id\":" + id + ",\"marking\":" + jstr(a.marking().to_string()) +
                     ",\"sim_time_ns\":" + std::to_string(a.sim_time_ns()) + ",\"is_frozen\":" +
                     (a.is_frozen() ? "true" : "false") + ",\"pos\":[" + num(w.x()) + "," +
                     num(w.y()) + "," + num(w.z()) + "],\"ori\":[" + num(o.psi_rad()) + "," +
                     num(o.theta_rad()) + "," + num(o.phi_rad()) + "],\"vel\":[" + num(v.x()) + "," +
                     num(v.y()) + "," + num(v.z()) + "],\"instance_alive\":" +
                     (info.instance_state == ALIVE_INSTANCE_STATE ? "true" : "false"));
            if (info.instance_state != ALIVE_INSTANCE_STATE) {
                // A dispose that arrives while a sample is unread marks that sample.
                p.report_dispose("aircraft", aircraft_r, info, &a);
            }
        }
        while (flight_r->take_next_sample(&fd, &info) == ReturnCode_t::RETCODE_OK) {
            busy = true;
            if (!info.valid_data) {
                p.report_dispose("flight_data", flight_r, info, &fd);
                continue;
            }
            const std::string h = handle_hex(info.instance_handle);
            const std::string id = entity_json(fd.entity_id());
            p.known["flight_data/" + h] = id;
            const auto& cs = fd.control_surfaces();
            emit("flight_data",
                 "\"handle\":" + jstr(h) + ",\"key_hash\":" + key_hash_of(flight_type, fd) +
                     ",\"entity_id\":" + id + ",\"sim_time_ns\":" + std::to_string(fd.sim_time_ns()) +
                     ",\"lat_deg\":" + num(fd.latitude_deg()) + ",\"lon_deg\":" +
                     num(fd.longitude_deg()) + ",\"alt_msl_m\":" + num(fd.alt_msl_m()) +
                     ",\"heading_rad\":" + num(fd.heading_true_rad()) + ",\"pitch_rad\":" +
                     num(fd.pitch_rad()) + ",\"roll_rad\":" + num(fd.roll_rad()) + ",\"tas_mps\":" +
                     num(fd.tas_mps()) + ",\"elevator_rad\":" + num(cs.elevator_rad()) +
                     ",\"aileron_right_rad\":" + num(cs.aileron_right_rad()) + ",\"rudder_rad\":" +
                     num(cs.rudder_rad()) + ",\"engine_rpm0\":" + num(fd.engine_rpm()[0]));
            if (info.instance_state != ALIVE_INSTANCE_STATE) {
                p.report_dispose("flight_data", flight_r, info, &fd);
            }
        }
        while (atmo_r->take_next_sample(&atmo, &info) == ReturnCode_t::RETCODE_OK) {
            busy = true;
            if (!info.valid_data) {
                p.report_dispose("atmosphere", atmo_r, info, &atmo);
                continue;
            }
            emit("atmosphere", "\"handle\":" + jstr(handle_hex(info.instance_handle)) +
                                   ",\"entity_id\":" + entity_json(atmo.entity_id()) +
                                   ",\"sim_time_ns\":" + std::to_string(atmo.sim_time_ns()) +
                                   ",\"temperature_k\":" + num(atmo.temperature_k()) +
                                   ",\"pressure_pa\":" + num(atmo.pressure_pa()));
        }
        while (ack_r->take_next_sample(&ack, &info) == ReturnCode_t::RETCODE_OK) {
            busy = true;
            if (!info.valid_data) continue;
            emit("acknowledge", "\"originating_entity\":" + entity_json(ack.originating_entity()) +
                                    ",\"receiving_entity\":" + entity_json(ack.receiving_entity()) +
                                    ",\"request_id\":" + std::to_string(ack.request_id()) +
                                    ",\"acknowledge_flag\":" + std::to_string(ack.acknowledge_flag()) +
                                    ",\"response_flag\":" + std::to_string(ack.response_flag()));
        }

        std::deque<std::string> todo;
        {
            std::lock_guard<std::mutex> lock(commands_mutex);
            todo.swap(commands);
        }
        bool quit = false;
        for (const std::string& line : todo) {
            std::istringstream in(line);
            std::string cmd;
            in >> cmd;
            if (cmd.empty()) continue;
            if (cmd == "quit") {
                quit = true;
                break;
            }
            unsigned s = 0, ap = 0, e = 0, seq = 0;
            in >> s >> ap >> e >> seq;
            bool ok = false;
            if (cmd == "pilot") {
                double roll = 0, pitch = 0, pedals = 0, thr = 0;
                in >> roll >> pitch >> pedals >> thr;
                if (in) {
                    msg::PilotInput m;
                    m.target(entity(s, ap, e));
                    m.sim_time_ns(wall_ns());
                    m.sequence_number(seq);
                    m.stick_roll_norm(static_cast<float>(roll));
                    m.stick_pitch_norm(static_cast<float>(pitch));
                    m.pedals_norm(static_cast<float>(pedals));
                    m.throttle_norm({static_cast<float>(thr), static_cast<float>(thr),
                                     static_cast<float>(thr), static_cast<float>(thr)});
                    m.gear_down(false);
                    ok = pilot_w->write(&m);
                }
            } else if (cmd == "autopilot") {
                int hdg_on = 0, alt_on = 0, spd_on = 0, vs_on = 0;
                double hdg = 0, alt = 0, spd = 0, vs = 0;
                in >> hdg_on >> hdg >> alt_on >> alt >> spd_on >> spd >> vs_on >> vs;
                if (in) {
                    msg::AutopilotCommand m;
                    m.target(entity(s, ap, e));
                    m.sim_time_ns(wall_ns());
                    m.sequence_number(seq);
                    m.heading_engaged(hdg_on != 0);
                    m.heading_true_rad(static_cast<float>(hdg));
                    m.altitude_engaged(alt_on != 0);
                    m.alt_msl_m(alt);
                    m.airspeed_engaged(spd_on != 0);
                    m.airspeed_kind(0);
                    m.airspeed_mps(static_cast<float>(spd));
                    m.vertical_speed_engaged(vs_on != 0);
                    m.vertical_speed_mps(static_cast<float>(vs));
                    ok = ap_w->write(&m);
                }
            } else if (cmd == "freeze" && in) {
                msg::StopFreeze m;
                m.originating_entity(entity(1, 1, 1));
                m.receiving_entity(entity(s, ap, e));
                m.request_id(seq);
                m.real_world_time_ns(0);
                m.reason(1);
                m.reflect_values(true);
                m.run_internal_simulation_clock(true);
                m.update_attributes(true);
                ok = freeze_w->write(&m);
            } else if (cmd == "resume" && in) {
                msg::StartResume m;
                m.originating_entity(entity(1, 1, 1));
                m.receiving_entity(entity(s, ap, e));
                m.request_id(seq);
                m.real_world_time_ns(0);
                m.sim_time_ns(0);
                ok = resume_w->write(&m);
            } else if (cmd == "remove" && in) {
                msg::RemoveEntity m;
                m.originating_entity(entity(1, 1, 1));
                m.receiving_entity(entity(s, ap, e));
                m.request_id(seq);
                ok = remove_w->write(&m);
            } else {
                emit("error", "\"message\":" + jstr("bad command: " + line));
                continue;
            }
            emit("sent", "\"what\":" + jstr(cmd) + ",\"ok\":" + (ok ? "true" : "false") +
                             ",\"seq\":" + std::to_string(seq));
        }
        if (quit || (stdin_closed && todo.empty())) {
            {
                std::lock_guard<std::mutex> lock(commands_mutex);
                if (!commands.empty()) continue;
            }
            break;
        }
        if (!busy) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    emit("exit", "\"code\":" + std::to_string(exit_code));
    p.dp->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(p.dp);
    return exit_code;
}
