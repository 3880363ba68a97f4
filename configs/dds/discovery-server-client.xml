<?xml version="1.0" encoding="UTF-8"?>
<!-- Client side of a Fast DDS Discovery Server, for networks without multicast (docs/fleet.md).
     Every coral-server and robot client loads this profile; they all discover each other through
     the discovery server at 127.0.0.1:11811 (Debian's fastdds-tools):
         fastdds discovery -i 0 -l 127.0.0.1 -p 11811
     or `fastdds discovery -x coral_discovery_server@configs/dds/discovery-server-server.xml`.
     Edit <address> to the discovery server's host for a network. The prefix is the one
     `fastdds discovery -i 0` takes (44.53.<id>.5f.45.50.52.4f.53.49.4d.41).
     coral-server: dds: {profiles_xml: configs/dds/discovery-server-client.xml,
                         participant_profile: coral_ds_client}
     coral-client: its dds-xml option names this file, dds-profile coral_ds_client
     Transports: shared memory (same host) and UDPv4 with 4 MiB buffers, as DdsConfig.hpp sets
     without a profile. Partitions (dds.partitions, the partition option) work on top unchanged. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>coral_ds_shm</transport_id>
        <type>SHM</type>
        <segment_size>33554432</segment_size>
        <maxMessageSize>4194304</maxMessageSize>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>coral_ds_udp</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="coral_ds_client">
      <rtps>
        <userTransports>
          <transport_id>coral_ds_shm</transport_id>
          <transport_id>coral_ds_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>127.0.0.1</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
