#pragma once
// A DDS participant with typed writers and readers, so server and client code never repeat the
// Fast DDS entity boilerplate. Writers and readers must be destroyed before their Participant.
#include <fastrtps/rtps/common/WriteParams.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "idl/dds/DdsConfig.hpp"
#include "idl/dds/SafeType.hpp"

namespace coral::dds {

using SampleIdentity = eprosima::fastrtps::rtps::SampleIdentity;
using SampleInfo = eprosima::fastdds::dds::SampleInfo;

template <typename PubSub>
class Writer {
  public:
    using Msg = typename PubSub::type;
    Writer(eprosima::fastdds::dds::Publisher* pub, eprosima::fastdds::dds::DataWriter* w)
        : pub_(pub), writer_(w) {}
    ~Writer() { pub_->delete_datawriter(writer_); }
    Writer(const Writer&) = delete;
    Writer& operator=(const Writer&) = delete;

    // Writes a sample; its identity (for request/reply matching) goes to *identity if given.
    bool Write(const Msg& msg, SampleIdentity* identity = nullptr) {
        eprosima::fastrtps::rtps::WriteParams params;
        const bool ok = writer_->write(const_cast<Msg*>(&msg), params);
        if (identity) *identity = params.sample_identity();
        return ok;
    }
    // Writes a reply whose related_sample_identity is the request's identity.
    bool WriteReply(const Msg& msg, const SampleIdentity& request) {
        eprosima::fastrtps::rtps::WriteParams params;
        params.related_sample_identity(request);
        return writer_->write(const_cast<Msg*>(&msg), params);
    }
    int MatchedReaders() const {
        eprosima::fastdds::dds::PublicationMatchedStatus status;
        writer_->get_publication_matched_status(status);
        return status.current_count;
    }
    eprosima::fastdds::dds::DataWriter* raw() { return writer_; }

  private:
    eprosima::fastdds::dds::Publisher* pub_;
    eprosima::fastdds::dds::DataWriter* writer_;
};

// A GUID (or its prefix) as Fast DDS prints it.
template <typename Guid>
std::string GuidText(const Guid& guid) {
    std::ostringstream out;
    out << guid;
    return out.str();
}

// The participant part of a writer's GUID, as text: who published a sample.
inline std::string ParticipantOf(const eprosima::fastrtps::rtps::GUID_t& writer) {
    return GuidText(writer.guidPrefix);
}

// A reader whose callback runs on a Fast DDS receive thread. The callback is guarded: an
// exception it throws is logged and the next sample is taken (an exception escaping into Fast
// DDS would end the process).
template <typename PubSub>
class Reader : public eprosima::fastdds::dds::DataReaderListener {
  public:
    using Msg = typename PubSub::type;
    using Callback = std::function<void(Msg&& msg, const SampleInfo& info)>;
    // Called with the writer's GUID when a matched writer goes away (its participant left or
    // was lost), on a Fast DDS thread; set before samples can arrive.
    using UnmatchedCallback = std::function<void(const eprosima::fastrtps::rtps::GUID_t& writer)>;
    explicit Reader(Callback cb, UnmatchedCallback unmatched = nullptr)
        : callback_(std::move(cb)), unmatched_(std::move(unmatched)) {}
    ~Reader() override {
        if (reader_) {
            reader_->set_listener(nullptr);
            sub_->delete_datareader(reader_);
        }
    }
    Reader(const Reader&) = delete;
    Reader& operator=(const Reader&) = delete;

    void Attach(eprosima::fastdds::dds::Subscriber* sub, eprosima::fastdds::dds::DataReader* r) {
        sub_ = sub;
        reader_ = r;
    }
    int MatchedWriters() const { return matched_.load(); }

    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
        Msg msg;
        SampleInfo info;
        for (;;) {
            try {
                if (reader->take_next_sample(&msg, &info) !=
                    eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
                    return;
                if (info.valid_data) callback_(std::move(msg), info);
            } catch (const std::exception& e) {
                Log(e.what());
            } catch (...) {
                Log("a non-standard exception");
            }
            msg = Msg();
        }
    }
    void on_subscription_matched(
        eprosima::fastdds::dds::DataReader*,
        const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override {
        matched_ = s.current_count;
        if (s.current_count_change < 0 && unmatched_) {
            try {
                unmatched_(eprosima::fastrtps::rtps::iHandle2GUID(s.last_publication_handle));
            } catch (const std::exception& e) {
                Log(e.what());
            } catch (...) {
                Log("a non-standard exception");
            }
        }
    }

  private:
    static void Log(const char* what) noexcept {
        try {
            spdlog::error("DDS reader callback failed (sample skipped, reader keeps serving): {}",
                          what);
        } catch (...) {
        }
    }
    Callback callback_;
    UnmatchedCallback unmatched_;
    eprosima::fastdds::dds::Subscriber* sub_ = nullptr;
    eprosima::fastdds::dds::DataReader* reader_ = nullptr;
    std::atomic<int> matched_{0};
};

// DDS partitions (PartitionQosPolicy) of a Publisher/Subscriber pair. Empty = the default
// partition: such endpoints match only other default-partition endpoints.
using Partitions = std::vector<std::string>;

// Whether Fast DDS's intraprocess delivery is off, as every Participant sets it on creation
// (Participant.cpp says why); for tests.
bool IntraprocessDeliveryIsOff();

class Participant {
  public:
    // Endpoint groups: group 0 is a Publisher and Subscriber in the default partition; AddGroup
    // adds a pair in the given partitions (a writer reaches the readers sharing any of its
    // publisher's partitions). Readers and writers are created in a group.
    using Group = int;
    // Throws std::runtime_error if the participant cannot be created (start-up path). With
    // security enabled, denied writers and readers (permissions) throw from CreateWriter/Reader.
    Participant(int domain, const std::string& name, const TransportConfig& transport,
                const SecurityConfig& security = {});
    ~Participant();
    Participant(const Participant&) = delete;
    Participant& operator=(const Participant&) = delete;

    // Throws std::runtime_error if Fast DDS refuses the publisher or subscriber.
    Group AddGroup(const Partitions& publish, const Partitions& subscribe);
    // Moves the group's publisher (and with it every writer in it) to other partitions at run
    // time (Publisher::set_qos; Partition is a mutable policy). Remote readers re-match after
    // discovery has exchanged the writers' new QoS. False when Fast DDS refuses.
    bool SetPublishPartitions(Group group, const Partitions& partitions);

    template <typename PubSub>
    std::unique_ptr<Writer<PubSub>> CreateWriter(const std::string& topic,
                                                 const eprosima::fastdds::dds::DataWriterQos& qos,
                                                 Group group = 0) {
        auto* t = GetTopic<PubSub>(topic);
        auto* pub = publishers_.at(static_cast<size_t>(group));
        auto* w = pub->create_datawriter(t, qos);
        if (!w) throw std::runtime_error("cannot create DDS writer on topic " + topic);
        return std::make_unique<Writer<PubSub>>(pub, w);
    }

    template <typename PubSub>
    std::unique_ptr<Reader<PubSub>> CreateReader(
        const std::string& topic, const eprosima::fastdds::dds::DataReaderQos& qos,
        typename Reader<PubSub>::Callback callback,
        typename Reader<PubSub>::UnmatchedCallback unmatched = nullptr, Group group = 0) {
        auto* t = GetTopic<PubSub>(topic);
        auto* sub = subscribers_.at(static_cast<size_t>(group));
        auto reader = std::make_unique<Reader<PubSub>>(std::move(callback), std::move(unmatched));
        auto* r = sub->create_datareader(t, qos, reader.get());
        if (!r) throw std::runtime_error("cannot create DDS reader on topic " + topic);
        reader->Attach(sub, r);
        return reader;
    }

    eprosima::fastdds::dds::DomainParticipant* raw() { return participant_; }

  private:
    template <typename PubSub>
    eprosima::fastdds::dds::Topic* GetTopic(const std::string& name) {
        std::lock_guard<std::mutex> lock(mutex_);
        auto it = topics_.find(name);
        if (it != topics_.end()) return it->second;
        eprosima::fastdds::dds::TypeSupport type(new SafeType<PubSub>());
        type.register_type(participant_);
        auto* topic = participant_->create_topic(name, type.get_type_name(),
                                                 eprosima::fastdds::dds::TOPIC_QOS_DEFAULT);
        if (!topic) throw std::runtime_error("cannot create DDS topic " + name);
        topics_[name] = topic;
        return topic;
    }

    eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
    std::vector<eprosima::fastdds::dds::Publisher*> publishers_;    // by group
    std::vector<eprosima::fastdds::dds::Subscriber*> subscribers_;  // by group
    std::mutex mutex_;
    std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

}  // namespace coral::dds
