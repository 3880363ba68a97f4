#include "idl/dds/Participant.hpp"

#include <fastrtps/xmlparser/XMLProfileManager.h>

namespace coral::dds {

using namespace eprosima::fastdds::dds;

namespace {

// Fast DDS 2.9 delivers between participants of one process by direct calls (intraprocess
// delivery), and a writer keeps a pointer to each such reader. When one of two participants in a
// process is deleted, the other's discovery writers can still call into its freed readers: the
// process crashes (seen: two coral::Client objects in one test, a call to address 0 from
// StatefulWriter::intraprocess_gap). With delivery off, participants of one process talk
// through the transports (shared memory, loopback UDP) like those of separate processes. Set
// once, after the XML profiles Fast DDS loads (they may set it too), before any participant.
void TurnOffIntraprocessDelivery() {
    static const bool done = [] {
        DomainParticipantFactory::get_instance()->load_profiles();
        eprosima::fastrtps::LibrarySettingsAttributes settings =
            eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings();
        settings.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
        eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(settings);
        return true;
    }();
    (void)done;
}

}  // namespace

bool IntraprocessDeliveryIsOff() {
    return eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings()
               .intraprocess_delivery == eprosima::fastrtps::INTRAPROCESS_OFF;
}

Participant::Participant(int domain, const std::string& name, const TransportConfig& transport,
                         const SecurityConfig& security) {
    TurnOffIntraprocessDelivery();
    participant_ = DomainParticipantFactory::get_instance()->create_participant(
        domain, MakeParticipantQos(name, transport, security));
    if (!participant_)
        throw std::runtime_error(
            "cannot create DDS participant on domain " + std::to_string(domain) +
            (security.enabled ? " with DDS Security (a certificate, key, governance or "
                                "permissions file was refused; the Fast DDS log above says which)"
                              : ""));
    AddGroup({}, {});
}

namespace {

PartitionQosPolicy PartitionPolicy(const Partitions& partitions) {
    PartitionQosPolicy policy;
    for (const auto& name : partitions) policy.push_back(name.c_str());
    return policy;
}

}  // namespace

Participant::Group Participant::AddGroup(const Partitions& publish, const Partitions& subscribe) {
    PublisherQos pub_qos = PUBLISHER_QOS_DEFAULT;
    pub_qos.partition(PartitionPolicy(publish));
    SubscriberQos sub_qos = SUBSCRIBER_QOS_DEFAULT;
    sub_qos.partition(PartitionPolicy(subscribe));
    auto* pub = participant_->create_publisher(pub_qos);
    auto* sub = participant_->create_subscriber(sub_qos);
    if (!pub || !sub) throw std::runtime_error("cannot create DDS publisher/subscriber");
    publishers_.push_back(pub);
    subscribers_.push_back(sub);
    return static_cast<Group>(publishers_.size() - 1);
}

bool Participant::SetPublishPartitions(Group group, const Partitions& partitions) {
    auto* pub = publishers_.at(static_cast<size_t>(group));
    PublisherQos qos;
    pub->get_qos(qos);
    qos.partition(PartitionPolicy(partitions));
    return pub->set_qos(qos) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
}

Participant::~Participant() {
    if (!participant_) return;
    participant_->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

}  // namespace coral::dds
