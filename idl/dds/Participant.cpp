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
    publisher_ = participant_->create_publisher(PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
    if (!publisher_ || !subscriber_)
        throw std::runtime_error("cannot create DDS publisher/subscriber");
}

Participant::~Participant() {
    if (!participant_) return;
    participant_->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

}  // namespace coral::dds
