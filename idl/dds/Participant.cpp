#include "idl/dds/Participant.hpp"

namespace coral::dds {

using namespace eprosima::fastdds::dds;

Participant::Participant(int domain, const std::string& name, const TransportConfig& transport,
                         const SecurityConfig& security) {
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
