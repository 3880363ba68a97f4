#pragma once
// Transport and QoS set-up shared by coral-server and the client library. The defaults are the
// ones measured for megabyte samples (FACTS.md section 5): a 32 MiB shared-memory segment with
// 4 MiB messages, and UDPv4 with 4 MiB socket buffers.
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <string>
#include <vector>

#include "idl/dds/Security.hpp"

namespace coral::dds {

enum class TransportKind { kShmAndUdp, kShmOnly, kUdpOnly };

struct TransportConfig {
    TransportKind kind = TransportKind::kShmAndUdp;
    uint32_t shm_segment_bytes = 32u << 20;
    uint32_t shm_max_message_bytes = 4u << 20;
    uint32_t udp_buffer_bytes = 4u << 20;
    // Interfaces (addresses) UDP may use; empty = all. Add "127.0.0.1" for loopback-only peers.
    std::vector<std::string> udp_interfaces;
    // Unicast peers for discovery without multicast ("192.168.1.10"); empty = multicast only.
    std::vector<std::string> initial_peers;
    // Optional Fast DDS XML profiles file and participant profile name in it. When set, the
    // participant QoS (transports, discovery, security) comes from that profile instead.
    std::string profiles_xml;
    std::string participant_profile;
};

// Parses "shm+udp", "shm", "udp"; returns false for anything else.
bool ParseTransportKind(const std::string& text, TransportKind& kind);

// Throws std::runtime_error when an XML profile is named but cannot be loaded, or when enabled
// security names missing files (start-up path). Security applies on top of an XML profile too.
eprosima::fastdds::dds::DomainParticipantQos MakeParticipantQos(
    const std::string& name, const TransportConfig& config, const SecurityConfig& security = {});

// RELIABLE + VOLATILE + KEEP_LAST(depth), realloc memory policy for unbounded sequences.
eprosima::fastdds::dds::DataWriterQos ReliableWriterQos(int depth);
eprosima::fastdds::dds::DataReaderQos ReliableReaderQos(int depth);

}  // namespace coral::dds
