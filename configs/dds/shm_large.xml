<?xml version="1.0" encoding="UTF-8"?>
<!-- Shared memory only (one host), 32 MiB segment and 4 MiB messages: the fastest set-up for
     megabyte scans (FACTS.md section 5). Participant profile "coral_shm". -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>coral_shm</transport_id>
        <type>SHM</type>
        <segment_size>33554432</segment_size>
        <maxMessageSize>4194304</maxMessageSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="coral_shm">
      <rtps>
        <userTransports>
          <transport_id>coral_shm</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
