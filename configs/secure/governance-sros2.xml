<?xml version="1.0" encoding="UTF-8"?>
<!-- mapalign's DDS Security governance (OMG DDS Security 1.1), the SROS 2 variant: every topic protected,
     rt/* too (make-test-credentials.sh --sros2; README "Security").
     make-test-credentials.sh signs it with the permissions CA (governance.p7s); README
     "Security". The first topic rule that matches a topic's name applies. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>230</max></id_range></domains>
      <!-- Every participant must authenticate (SROS 2 fleets: the robots have identities too). -->
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <!-- Only participants whose permissions grant this domain join it. -->
      <enable_join_access_control>true</enable_join_access_control>
      <!-- Endpoint announcements and liveliness of protected topics are encrypted; whole RTPS
           messages are not (data and metadata are encrypted per topic). -->
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <!-- ROS 2 topics of an SROS 2 fleet: authenticated, access-controlled, encrypted (the
               robots' permissions grant their own rt/<ns>/map). -->
          <topic_expression>rt/*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
        <topic_rule>
          <!-- Everything else (mapalign/*): only granted identities read or write, payloads and
               submessages encrypted. -->
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
