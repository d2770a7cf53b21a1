<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS 2.x XML profile: UDPv4 only, no shared memory, no data-sharing, so that every RTPS
  message of a participant goes over UDP, where Wireshark/tshark's RTPS dissector sees it
  (README.md, "Watching a run"). Load it with
      FASTRTPS_DEFAULT_PROFILES_FILE=dds/profiles/udp_only.xml <fast dds application>
  It applies to entities created from the default QoS of the factory (XML default profiles).
  kneecosim's own executables build their QoS in code: for them `--dds-transport udp` is the
  equivalent (same three settings), on every process of the run and on the tools.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>kneecosim_udpv4</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="kneecosim_udp_only_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>kneecosim_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <data_writer profile_name="kneecosim_udp_only_writer" is_default_profile="true">
      <qos>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
    </data_writer>

    <data_reader profile_name="kneecosim_udp_only_reader" is_default_profile="true">
      <qos>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
    </data_reader>
  </profiles>
</dds>
