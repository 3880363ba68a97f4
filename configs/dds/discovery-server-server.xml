<?xml version="1.0" encoding="UTF-8"?>
<!-- Server side of a Fast DDS Discovery Server (docs/fleet.md): the same server as
         fastdds discovery -i 0 -l 127.0.0.1 -p 11811
     started from this file instead:
         fastdds discovery -x coral_discovery_server@configs/dds/discovery-server-server.xml
     Its GUID prefix is the one of server id 0, which configs/dds/discovery-server-client.xml
     names; edit <address> to the host's address that robots and coral-servers reach. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="coral_discovery_server">
      <rtps>
        <prefix>44.53.00.5f.45.50.52.4f.53.49.4d.41</prefix>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SERVER</discoveryProtocol>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
                <port>11811</port>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
