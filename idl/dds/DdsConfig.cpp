#include "idl/dds/DdsConfig.hpp"

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <stdexcept>

namespace coral::dds {

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

bool ParseTransportKind(const std::string& text, TransportKind& kind) {
    if (text == "shm+udp")
        kind = TransportKind::kShmAndUdp;
    else if (text == "shm")
        kind = TransportKind::kShmOnly;
    else if (text == "udp")
        kind = TransportKind::kUdpOnly;
    else
        return false;
    return true;
}

namespace {

void AddSecurity(const SecurityConfig& security, DomainParticipantQos& qos) {
    auto resolved = ResolveSecurityFiles(security);
    if (!resolved.ok()) throw std::runtime_error(resolved.status().message());
    ApplySecurity(*resolved, qos);
}

}  // namespace

DomainParticipantQos MakeParticipantQos(const std::string& name, const TransportConfig& config,
                                        const SecurityConfig& security) {
    DomainParticipantQos qos = PARTICIPANT_QOS_DEFAULT;
    if (!config.profiles_xml.empty()) {
        auto* factory = DomainParticipantFactory::get_instance();
        if (factory->load_XML_profiles_file(config.profiles_xml) != ReturnCode_t::RETCODE_OK) {
            throw std::runtime_error("cannot load DDS profiles file " + config.profiles_xml);
        }
        if (factory->get_participant_qos_from_profile(config.participant_profile, qos) !=
            ReturnCode_t::RETCODE_OK) {
            throw std::runtime_error("no participant profile '" + config.participant_profile +
                                     "' in " + config.profiles_xml);
        }
        qos.name(name);
        AddSecurity(security, qos);
        return qos;
    }
    qos.name(name);
    qos.transport().use_builtin_transports = false;
    if (config.kind != TransportKind::kUdpOnly) {
        auto shm = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>();
        shm->segment_size(config.shm_segment_bytes);
        shm->max_message_size(config.shm_max_message_bytes);
        qos.transport().user_transports.push_back(shm);
    }
    if (config.kind != TransportKind::kShmOnly) {
        auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
        udp->sendBufferSize = config.udp_buffer_bytes;
        udp->receiveBufferSize = config.udp_buffer_bytes;
        udp->interfaceWhiteList = config.udp_interfaces;
        qos.transport().user_transports.push_back(udp);
        qos.transport().send_socket_buffer_size = config.udp_buffer_bytes;
        qos.transport().listen_socket_buffer_size = config.udp_buffer_bytes;
    }
    for (const auto& peer : config.initial_peers) {
        eprosima::fastrtps::rtps::Locator_t locator;
        eprosima::fastrtps::rtps::IPLocator::setIPv4(locator, peer);
        locator.kind = LOCATOR_KIND_UDPv4;
        qos.wire_protocol().builtin.initialPeersList.push_back(locator);
    }
    AddSecurity(security, qos);
    return qos;
}

namespace {
// How often a reliable writer with unacknowledged samples sends a heartbeat.
const eprosima::fastrtps::Duration_t kHeartbeatPeriod(0, 100 * 1000 * 1000);
}  // namespace

DataWriterQos ReliableWriterQos(int depth) {
    DataWriterQos qos = DATAWRITER_QOS_DEFAULT;
    qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
    qos.durability().kind = VOLATILE_DURABILITY_QOS;
    qos.history().kind = KEEP_LAST_HISTORY_QOS;
    qos.history().depth = depth;
    // A sample the transport dropped (a shared-memory segment full of megabyte frames) is sent
    // again when the reader answers the writer's next heartbeat; Fast DDS's default period of 3 s
    // outlasts a request's 2 s timeout. 100 ms bounds the repair (docs/reliability.md).
    qos.reliable_writer_qos().times.heartbeatPeriod = kHeartbeatPeriod;
    qos.endpoint().history_memory_policy =
        eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
    return qos;
}

DataReaderQos ReliableReaderQos(int depth) {
    DataReaderQos qos = DATAREADER_QOS_DEFAULT;
    qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
    qos.durability().kind = VOLATILE_DURABILITY_QOS;
    qos.history().kind = KEEP_LAST_HISTORY_QOS;
    qos.history().depth = depth;
    qos.endpoint().history_memory_policy =
        eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
    return qos;
}

}  // namespace coral::dds
